//! Colours: the series palette, the diverging map (shared with the renderer) and the heat maps' colour maps.

/// An RGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// The default colour cycle (matplotlib's "tab10"), used for series without a colour.
pub const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// The blue–white–red diverging map (ColorBrewer RdBu, reversed): `t = 0` is dark blue,
/// `t = 0.5` white, `t = 1` dark red. `t` is clamped to [0, 1]; a non-finite `t` gives
/// the neutral grey [`MISSING_COLOR`].
pub fn diverging_color(t: f64) -> Rgb {
    pub(super) const ANCHORS: [Rgb; 9] = [
        [33, 102, 172],
        [67, 147, 195],
        [146, 197, 222],
        [209, 229, 240],
        [247, 247, 247],
        [253, 219, 199],
        [244, 165, 130],
        [214, 96, 77],
        [178, 24, 43],
    ];
    interpolate(&ANCHORS, t)
}

/// Colour of a value that is missing or not finite.
pub const MISSING_COLOR: Rgb = [190, 190, 190];

pub(super) fn interpolate(anchors: &[Rgb], t: f64) -> Rgb {
    if !t.is_finite() || anchors.is_empty() {
        return MISSING_COLOR;
    }
    let t = t.clamp(0.0, 1.0) * (anchors.len() - 1) as f64;
    let i = (t.floor() as usize).min(anchors.len().saturating_sub(2));
    let f = t - i as f64;
    let a = anchors[i];
    let b = anchors[(i + 1).min(anchors.len() - 1)];
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

/// A colour map for heat maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Colormap {
    /// Blue–white–red ([`diverging_color`]), for signed quantities such as a hinge sine.
    #[default]
    Diverging,
    /// Viridis, for positive quantities.
    Viridis,
}

impl Colormap {
    /// The colour of `t` in [0, 1] (clamped; non-finite gives [`MISSING_COLOR`]).
    pub fn color(self, t: f64) -> Rgb {
        match self {
            Colormap::Diverging => diverging_color(t),
            Colormap::Viridis => {
                const ANCHORS: [Rgb; 9] = [
                    [68, 1, 84],
                    [71, 44, 122],
                    [59, 81, 139],
                    [44, 113, 142],
                    [33, 144, 141],
                    [39, 173, 129],
                    [92, 200, 99],
                    [170, 220, 50],
                    [253, 231, 37],
                ];
                interpolate(&ANCHORS, t)
            }
        }
    }
}

//! What a figure is, as plain data: series on two axes ([`Figure`]), a matrix of cells ([`Heatmap`]).

use super::*;

/// Largest accepted image side in pixels (guards against absurd allocations).
pub const MAX_IMAGE_SIDE: u32 = 16_384;

/// Most cells a heat map draws along each axis; larger matrices are averaged into bins.
pub const MAX_HEATMAP_CELLS: usize = 600;

/// How a series is drawn. Error bars are drawn for any kind whose series has `yerr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesKind {
    /// A solid polyline through the points in the given order.
    #[default]
    Line,
    /// A dashed polyline (fits, theory curves).
    DashedLine,
    /// Filled circular markers.
    Points,
    /// Hollow circles, larger than [`SeriesKind::Points`], for marking selected points
    /// on top of another series (e.g. transition states in red).
    Circles,
    /// A histogram: `xs` are bin centres (increasing), `ys` the bar heights; bin edges lie
    /// halfway between neighbouring centres.
    Histogram,
}

/// The shape of a [`SeriesKind::Points`] series' markers, so that series stay apart where
/// their colours come close (more series than the palette has colours, or colour-blind
/// readers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// A filled disc.
    #[default]
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle, apex up.
    Triangle,
    /// A filled diamond.
    Diamond,
    /// An upright cross.
    Cross,
}

impl Marker {
    /// Every marker, in the order [`Marker::nth`] cycles through.
    pub const ALL: [Marker; 5] = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Cross,
    ];

    /// The `i`-th marker of a cycle that, beside the 10 colours of [`PALETTE`], gives the
    /// first 20 series distinct (colour, marker) pairs.
    pub fn nth(i: usize) -> Marker {
        Marker::ALL[(i + i / PALETTE.len()) % Marker::ALL.len()]
    }
}

/// One named data series of a [`Figure`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry; an empty name keeps the series out of the legend.
    pub name: String,
    /// How the series is drawn.
    pub kind: SeriesKind,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates, as many as `xs`.
    pub ys: Vec<f64>,
    /// Symmetric one-sigma error of each ordinate, drawn as vertical bars; entries that
    /// are negative or not finite get no bar.
    pub yerr: Option<Vec<f64>>,
    /// Colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Rgb>,
    /// The markers' shape (points only).
    pub marker: Marker,
}

impl Series {
    pub(super) fn with_kind(kind: SeriesKind, name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Series {
            name: name.to_string(),
            kind,
            xs,
            ys,
            yerr: None,
            color: None,
            marker: Marker::Circle,
        }
    }

    /// A solid line.
    pub fn line(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Line, name, xs, ys)
    }

    /// A dashed line.
    pub fn dashed(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::DashedLine, name, xs, ys)
    }

    /// Filled markers.
    pub fn points(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Points, name, xs, ys)
    }

    /// Hollow circles marking points.
    pub fn circles(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Circles, name, xs, ys)
    }

    /// A histogram over bin centres `xs`.
    pub fn histogram(name: &str, centres: Vec<f64>, heights: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Histogram, name, centres, heights)
    }

    /// The same series with error bars.
    pub fn with_errors(mut self, yerr: Vec<f64>) -> Self {
        self.yerr = Some(yerr);
        self
    }

    /// The same series in a given colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// The same series with markers of another shape.
    pub fn with_marker(mut self, marker: Marker) -> Self {
        self.marker = marker;
        self
    }
}

/// Where the legend sits inside the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Top right corner.
    #[default]
    UpperRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom right corner.
    LowerRight,
    /// Bottom left corner.
    LowerLeft,
    /// To the right of the plotting area, outside the data (the plot narrows to make
    /// room).
    Outside,
    /// No legend.
    None,
}

/// A 2D plot of one or more series. `save` writes `STEM.png` and `STEM.svg`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the plot; may be empty.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Logarithmic horizontal axis (non-positive values are skipped).
    pub x_log: bool,
    /// Logarithmic vertical axis (non-positive values are skipped).
    pub y_log: bool,
    /// The data, drawn in order (later series on top).
    pub series: Vec<Series>,
    /// Fixed horizontal range; `None` fits the data with padding.
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range; `None` fits the data with padding.
    pub y_range: Option<(f64, f64)>,
    /// Make one unit the same length on both axes (linear axes only), e.g. for the end
    /// point's path in the XY plane. The fitted ranges are widened to achieve it.
    pub equal_aspect: bool,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Image size in pixels (SVG user units).
    pub size: (u32, u32),
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_log: false,
            y_log: false,
            series: Vec::new(),
            x_range: None,
            y_range: None,
            equal_aspect: false,
            legend: LegendPosition::UpperRight,
            size: (1000, 700),
        }
    }
}

/// How a heat map's values are mapped onto its colour map.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ColorRange {
    /// From the smallest to the largest finite value.
    Auto,
    /// Symmetric about zero, ±(largest finite |value|): white is zero on the diverging map.
    #[default]
    Symmetric,
    /// A fixed range (low, high), low < high; values outside are clamped.
    Fixed(f64, f64),
}

/// A matrix of values drawn as coloured cells, with a colour bar: for example a
/// kymograph of the hinge sine with one row per dimer ring and one column per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Title above the plot; may be empty.
    pub title: String,
    /// Label of the horizontal axis (the columns, e.g. time).
    pub x_label: String,
    /// Label of the vertical axis (the rows).
    pub y_label: String,
    /// Label along the colour bar.
    pub colorbar_label: String,
    /// Number of rows; row 0 is drawn at the bottom.
    pub n_rows: usize,
    /// Number of columns; column 0 is drawn on the left.
    pub n_cols: usize,
    /// Row-major values, `values[row * n_cols + col]`; non-finite cells are grey.
    pub values: Vec<f64>,
    /// Horizontal coordinates of the left edge of column 0 and the right edge of the last.
    pub x_extent: (f64, f64),
    /// Vertical coordinates of the bottom edge of row 0 and the top edge of the last.
    pub y_extent: (f64, f64),
    /// Mapping of values onto colours.
    pub color_range: ColorRange,
    /// The colour map.
    pub colormap: Colormap,
    /// Image size in pixels (SVG user units).
    pub size: (u32, u32),
}

impl Default for Heatmap {
    fn default() -> Self {
        Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            n_rows: 0,
            n_cols: 0,
            values: Vec::new(),
            x_extent: (0.0, 1.0),
            y_extent: (0.0, 1.0),
            color_range: ColorRange::Symmetric,
            colormap: Colormap::Diverging,
            size: (1000, 600),
        }
    }
}

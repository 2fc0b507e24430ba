use super::*;
use std::fs;

fn power_law_figure() -> Figure {
    let ns = [7.0, 10.0, 13.0, 16.0, 20.0, 25.0];
    let d: Vec<f64> = ns.iter().map(|n: &f64| 3.0 * n.powf(-1.5)).collect();
    let err: Vec<f64> = d.iter().map(|v| 0.12 * v).collect();
    let fit_n: Vec<f64> = (0..50)
        .map(|i| 6.0 * (28.0f64 / 6.0).powf(i as f64 / 49.0))
        .collect();
    let fit: Vec<f64> = fit_n.iter().map(|n| 3.0 * n.powf(-1.5)).collect();
    Figure {
        x_log: true,
        y_log: true,
        ..Figure::new("Angular mobility", "N", "D̃_φ")
    }
    .with(Series::points("simulation", ns.to_vec(), d).with_errors(err))
    .with(Series::dashed("fit ∝ N^-1.5", fit_n, fit))
}

#[test]
fn writes_png_and_svg_that_decode() {
    let dir = tempfile::tempdir().unwrap();
    let paths = power_law_figure().save(dir.path(), "mobility").unwrap();
    assert_eq!(paths.len(), 2);
    let png = fs::read(dir.path().join("mobility.png")).unwrap();
    assert_eq!(png_dimensions(&png).unwrap(), (1000, 700));
    let svg = fs::read_to_string(dir.path().join("mobility.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("Angular mobility") && svg.contains("simulation"));
    // No temporary file is left behind.
    let names: Vec<_> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn empty_and_inconsistent_data_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let empty = Figure::new("empty", "x", "y");
    assert!(matches!(
        empty.save(dir.path(), "e"),
        Err(PlotError::NoData(_))
    ));
    let nan = Figure::new("nan", "x", "y").with(Series::line("a", vec![f64::NAN], vec![1.0]));
    assert!(matches!(
        nan.save(dir.path(), "n"),
        Err(PlotError::NoData(_))
    ));
    let negative_log = Figure {
        y_log: true,
        ..Figure::new("log", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![-1.0, 0.0]))
    };
    assert!(matches!(
        negative_log.save(dir.path(), "l"),
        Err(PlotError::NoData(_))
    ));
    let mismatch = Figure::new("m", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![1.0]));
    assert!(matches!(
        mismatch.save(dir.path(), "m"),
        Err(PlotError::Invalid { .. })
    ));
    let bad_err = Figure::new("m", "x", "y")
        .with(Series::points("a", vec![1.0, 2.0], vec![1.0, 2.0]).with_errors(vec![0.1]));
    assert!(matches!(
        bad_err.save(dir.path(), "m"),
        Err(PlotError::Invalid { .. })
    ));
    let ok = Figure::new("ok", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![1.0, 3.0]));
    let bad_range = Figure {
        x_range: Some((2.0, 1.0)),
        ..ok.clone()
    };
    assert!(matches!(
        bad_range.save(dir.path(), "r"),
        Err(PlotError::Invalid { .. })
    ));
    assert!(matches!(
        ok.save(dir.path(), "../x"),
        Err(PlotError::Invalid { .. })
    ));
    assert!(matches!(
        ok.save(dir.path(), ""),
        Err(PlotError::Invalid { .. })
    ));
    let tiny = Figure {
        size: (0, 0),
        ..ok.clone()
    };
    assert!(matches!(
        tiny.save(dir.path(), "t"),
        Err(PlotError::Invalid { .. })
    ));
    // Nothing was written by the failed calls.
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn unusable_points_are_skipped_and_ranges_padded() {
    let fig = Figure {
        x_log: true,
        ..Figure::new("", "x", "y").with(Series::line(
            "",
            vec![-1.0, 0.0, 1.0, f64::INFINITY, 10.0, 100.0],
            vec![5.0, 5.0, 1.0, 2.0, f64::NAN, 3.0],
        ))
    };
    let p = fig.prepare().unwrap();
    // Usable: (1, 1) and (100, 3); padded by 5 % of two decades on the log axis.
    assert!((p.x.lo.log10() + 0.1).abs() < 1e-12, "{}", p.x.lo);
    assert!((p.x.hi.log10() - 2.1).abs() < 1e-12, "{}", p.x.hi);
    assert!((p.y.lo - 0.9).abs() < 1e-12 && (p.y.hi - 3.1).abs() < 1e-12);
    assert_eq!(p.x.major, vec![1.0, 10.0, 100.0]);
    // Unusable points leave gaps: (1, 1) and (100, 3) are not joined.
    assert!(p.polylines(&fig.series[0]).is_empty());
    let gap = Figure::new("", "", "").with(Series::line(
        "",
        vec![1.0, 2.0, 3.0, 4.0, 5.0],
        vec![1.0, 2.0, f64::NAN, 4.0, 5.0],
    ));
    let p = gap.prepare().unwrap();
    assert_eq!(
        p.polylines(&gap.series[0]),
        vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(4.0, 4.0), (5.0, 5.0)]]
    );
    // A constant series still gets a non-empty range.
    let flat = Figure::new("", "", "").with(Series::points("", vec![2.0, 2.0], vec![0.0, 0.0]));
    let p = flat.prepare().unwrap();
    assert!(p.x.lo < 2.0 && p.x.hi > 2.0 && p.y.lo < 0.0 && p.y.hi > 0.0);
}

#[test]
fn error_bars_widen_the_range() {
    let fig = Figure::new("", "", "")
        .with(Series::points("", vec![0.0, 1.0], vec![1.0, 1.0]).with_errors(vec![0.5, 2.0]));
    let p = fig.prepare().unwrap();
    assert!(p.y.lo < -1.0 && p.y.hi > 3.0, "{:?}", (p.y.lo, p.y.hi));
}

#[test]
fn equal_aspect_gives_equal_units() {
    let fig = Figure {
        equal_aspect: true,
        ..Figure::new("end point", "X", "Y").with(Series::points(
            "",
            vec![-1.0, 1.0],
            vec![-0.2, 0.2],
        ))
    };
    let p = fig.prepare().unwrap();
    let (pw, ph) = fig.plot_pixels();
    let sx = (p.x.hi - p.x.lo) / pw;
    let sy = (p.y.hi - p.y.lo) / ph;
    assert!((sx / sy - 1.0).abs() < 1e-12);
    let log = Figure { x_log: true, ..fig };
    assert!(matches!(log.prepare(), Err(PlotError::Invalid { .. })));
}

#[test]
fn clipping_keeps_segments_inside() {
    let clipped = clip_segment((-1.0, 0.5), (2.0, 0.5), (0.0, 1.0), (0.0, 1.0)).unwrap();
    assert_eq!(clipped, ((0.0, 0.5), (1.0, 0.5)));
    assert!(clip_segment((-1.0, 2.0), (2.0, 2.0), (0.0, 1.0), (0.0, 1.0)).is_none());
}

#[test]
fn tick_labels() {
    assert_eq!(format_log_tick(100.0), "100");
    assert_eq!(format_log_tick(0.01), "0.01");
    assert_eq!(format_log_tick(1e-5), "10⁻⁵");
    assert_eq!(format_log_tick(2e6), "2×10⁶");
    assert_eq!(format_scientific(2.5e-4), "2.5×10⁻⁴");
    let a = Axis::new(-0.13, 0.13, false);
    assert!(a.major.contains(&0.0));
    assert_eq!(a.label(0.05), "0.05");
    // Less than a decade: finer mantissas about evenly spread on the log scale,
    // rather than just 10 and 20 (or 8, 9, 10, 20).
    let narrow = Axis::new(6.0, 28.0, true);
    assert_eq!(narrow.major, vec![6.0, 8.0, 10.0, 14.0, 18.0, 25.0]);
    let fig8 = Axis::new(7.5, 21.0, true);
    assert_eq!(fig8.major, vec![8.0, 10.0, 12.0, 14.0, 16.0, 20.0]);
    assert_eq!(fig8.label(12.0), "12");
    let small = Axis::new(0.11, 0.33, true);
    assert!(small.major.contains(&0.12), "{:?}", small.major);
    assert_eq!(small.label(0.12), "0.12");
    let wide = Axis::new(0.5, 3000.0, true);
    assert_eq!(wide.major, vec![1.0, 10.0, 100.0, 1000.0]);
    let narrower = Axis::new(12.0, 18.0, true);
    assert_eq!(narrower.major, vec![12.0, 14.0, 16.0, 18.0]);
    let narrowest = Axis::new(12.0, 13.0, true);
    assert!(narrowest.major.len() >= 3);
    assert_eq!(narrower.label(14.0), "14");
}

#[test]
fn diverging_map_is_blue_white_red() {
    let blue = diverging_color(0.0);
    let white = diverging_color(0.5);
    let red = diverging_color(1.0);
    assert!(blue[2] > blue[0] && red[0] > red[2]);
    assert!(white.iter().all(|c| *c > 240));
    assert_eq!(diverging_color(f64::NAN), MISSING_COLOR);
    assert_eq!(diverging_color(-3.0), blue);
}

#[test]
fn heatmap_checks_and_bins() {
    let dir = tempfile::tempdir().unwrap();
    let bad = Heatmap {
        n_rows: 2,
        n_cols: 3,
        values: vec![0.0; 5],
        ..Heatmap::default()
    };
    assert!(matches!(
        bad.save(dir.path(), "h"),
        Err(PlotError::Invalid { .. })
    ));
    let nan = Heatmap {
        n_rows: 1,
        n_cols: 2,
        values: vec![f64::NAN; 2],
        ..Heatmap::default()
    };
    assert!(matches!(
        nan.save(dir.path(), "h"),
        Err(PlotError::NoData(_))
    ));
    assert!(matches!(
        Heatmap::default().save(dir.path(), "h"),
        Err(PlotError::NoData(_))
    ));
    let cols = 2 * MAX_HEATMAP_CELLS;
    let wide = Heatmap {
        n_rows: 2,
        n_cols: cols,
        values: (0..2 * cols)
            .map(|i| if i < cols { -1.0 } else { 0.5 })
            .collect(),
        ..Heatmap::default()
    };
    let p = wide.prepare().unwrap();
    assert_eq!((p.rows, p.cols), (2, MAX_HEATMAP_CELLS));
    assert_eq!((p.lo, p.hi), (-1.0, 1.0));
    assert!(p.cells[..MAX_HEATMAP_CELLS].iter().all(|v| *v == -1.0));
    assert!(p.cells[MAX_HEATMAP_CELLS..].iter().all(|v| *v == 0.5));
    let paths = wide.save(dir.path(), "kymo").unwrap();
    assert_eq!(
        png_dimensions(&fs::read(&paths[0]).unwrap()).unwrap(),
        (1000, 600)
    );
}

#[test]
fn png_encoder_round_trips_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("raw.png");
    write_png_atomic(&path, 7, 5, &[200u8; 7 * 5 * 3]).unwrap();
    assert_eq!(png_dimensions(&fs::read(&path).unwrap()).unwrap(), (7, 5));
    assert!(write_png_atomic(&path, 7, 5, &[0u8; 3]).is_err());
    assert!(!temporary_path(&path).exists());
}

/// The x attribute of the SVG `<text>` element that holds `label`.
fn text_x(svg: &str, label: &str) -> Option<f64> {
    // plotters writes the text on its own line inside the element.
    let end = svg
        .find(&format!(">\n{label}\n<"))
        .or_else(|| svg.find(&format!(">{label}<")))?;
    let start = svg[..end].rfind("<text")?;
    let tag = &svg[start..end];
    let x = tag.split(" x=\"").nth(1)?.split('"').next()?;
    x.parse().ok()
}

#[test]
fn an_outside_legend_sits_right_of_the_data_and_markers_keep_series_apart() {
    let dir = tempfile::tempdir().unwrap();
    let mut fig = Figure::new("eleven families", "μc (kB T0)", "ΔE (kB T0)");
    for i in 0..11 {
        let x: Vec<f64> = (0..5).map(|k| k as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| v + i as f64).collect();
        fig = fig.with(
            Series::points(&format!("family {i}"), x, y)
                .with_color(PALETTE[i % PALETTE.len()])
                .with_marker(Marker::nth(i)),
        );
    }
    // The first and the eleventh share a colour, not a marker; the first 20 pairs differ.
    let pairs: std::collections::BTreeSet<(usize, usize)> = (0..20)
        .map(|i| (i % PALETTE.len(), Marker::nth(i) as usize))
        .collect();
    assert_eq!(pairs.len(), 20);
    fig.legend = LegendPosition::Outside;
    fig.save(dir.path(), "out").unwrap();
    let svg = fs::read_to_string(dir.path().join("out.svg")).unwrap();
    let plot_right = fig.size.0 as f64 - outside_legend_width(&fig) as f64;
    for i in 0..11 {
        let x = text_x(&svg, &format!("family {i}")).expect("a legend entry");
        assert!(
            x > plot_right,
            "family {i} at x = {x}, the plot ends at {plot_right}"
        );
    }
    // Squares, triangles, diamonds and crosses are polygons; discs are circles.
    assert!(
        svg.matches("<polygon").count() >= 4 * 5,
        "markers drawn as polygons"
    );
    assert!(svg.contains("<circle"));
}

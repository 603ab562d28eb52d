use super::*;

fn font() {
    assert!(
        crate::simulate::outputs::font(),
        "the tests draw text: DejaVu Sans is needed"
    );
}

fn px(rgb: &[u8], x: i32, y: i32) -> (u8, u8, u8) {
    let i = 3 * (y as usize * SIZE.0 as usize + x as usize);
    (rgb[i], rgb[i + 1], rgb[i + 2])
}

/// Is the pixel (mostly) the palette colour `k` (the core of a stroke or a marker)?
fn is_color(p: (u8, u8, u8), k: usize) -> bool {
    let c = color(k);
    let d =
        (p.0 as i32 - c.0 as i32).abs() + (p.1 as i32 - c.1 as i32).abs() + (p.2 as i32 - c.2 as i32).abs();
    d < 90
}

/// A series that leaves its axes far and jumps at the start: t in [0, 10] with the abscissa
/// drawn over [1, 9], a spike to ±1e300 and a NaN before t = 1, a vertical jump at t = 2,
/// a one-sample spike to near the top of the axis at t = 5.
fn hostile() -> Vec<(f64, f64)> {
    let mut pts = vec![
        (0.0, 1e300),
        (0.001, -1e300),
        (0.002, f64::NAN),
        (0.003, f64::INFINITY),
        (0.5, 5e6),
    ];
    for i in 0..=1000 {
        let t = 1.0 + 8.0 * i as f64 / 1000.0;
        let y = if t < 2.0 {
            -0.9
        } else {
            0.9 * (3.0 * (t - 2.0)).cos()
        };
        // A one-sample spike up and back down (a sharp reversal) at t = 5.
        pts.push((t, if i == 500 { 1.19 } else { y }));
    }
    pts.push((9.5, -1e12));
    pts.push((10.0, 1e300));
    pts
}

fn figure_of(lines: Vec<Line>, y: Option<(f64, f64)>) -> Figure {
    let mut f = Figure::single(
        "A rasteriser test: β̇ against t",
        "time t [s]",
        "dβ/dt [rad/s]",
        lines,
    );
    f.x_range = Some((1.0, 9.0));
    if let Body::Panels(ps) = &mut f.body {
        ps[0].y_range = y;
    }
    f
}

#[test]
fn lines_never_draw_outside_their_plotting_area() {
    font();
    let y = Some((-1.2, 1.2));
    let drawn = figure_of(vec![Line::new("dβ/dt", hostile(), 0)], y);
    // The same figure without the line's points: the frame, ticks, labels and title alone.
    let bare = figure_of(vec![Line::new("dβ/dt", vec![], 0)], y);
    let (a, rects) = rgb(&drawn).unwrap();
    let (b, _) = rgb(&bare).unwrap();
    let ((x0, x1), (y0, y1)) = rects[0];
    assert!(x1 - x0 > 500 && y1 - y0 > 250, "{:?}", rects);
    let mut outside = 0;
    for yy in 0..SIZE.1 as i32 {
        for xx in 0..SIZE.0 as i32 {
            // One pixel of the two-pixel stroke may fall on the frame's last row or column.
            let near = xx >= x0 - 1 && xx <= x1 + 1 && yy >= y0 - 1 && yy <= y1 + 1;
            if !near && px(&a, xx, yy) != px(&b, xx, yy) {
                outside += 1;
            }
        }
    }
    assert_eq!(outside, 0, "pixels changed by the line outside the plotting area");
    // The line is there: the vertical jump at t = 2 is a run of stroke pixels in its column.
    let frame = Frame {
        x: (1.0, 9.0),
        y: (-1.2, 1.2),
        px: (x0, x1),
        py: (y0, y1),
    };
    let (jx, _) = frame.to_px((2.0, 0.0));
    let (_, top) = frame.to_px((2.0, 0.8));
    let (_, bottom) = frame.to_px((2.0, -0.8));
    let run = (top..=bottom)
        .filter(|yy| (jx - 1..=jx + 1).any(|xx| is_color(px(&a, xx, *yy), 0)))
        .count();
    assert_eq!(run as i32, bottom - top + 1, "the jump at t = 2 is drawn whole");
}

#[test]
fn a_continuous_line_has_no_gaps() {
    font();
    // A closed circle of 2001 points (sub-pixel segments, the path meeting itself) and a
    // steep line, as the bitmap back end's polygon strokes broke them.
    let circle: Vec<(f64, f64)> = (0..=2000)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 2000.0;
            (0.5 * a.sin(), 0.5 - 0.5 * a.cos())
        })
        .collect();
    let mut f = Figure::single("circle", "X [m]", "Y [m]", vec![Line::new("path", circle, 0)]);
    f.equal_aspect = true;
    let (a, rects) = rgb(&f).unwrap();
    let ((x0, x1), (y0, y1)) = rects[0];
    let cols: Vec<i32> = (x0..=x1)
        .filter(|xx| (y0..=y1).any(|yy| is_color(px(&a, *xx, yy), 0)))
        .collect();
    let (first, last) = (cols[0], *cols.last().unwrap());
    assert!(last - first > 200, "{first}..{last}");
    for xx in first..=last {
        // Every column across the circle crosses it twice: top and bottom.
        let hits: Vec<i32> = (y0..=y1).filter(|yy| is_color(px(&a, xx, *yy), 0)).collect();
        let runs = 1 + hits.windows(2).filter(|w| w[1] > w[0] + 1).count();
        let inner = xx > first + 8 && xx < last - 8;
        assert!(!hits.is_empty() && (!inner || runs >= 2), "column {xx}: {hits:?}");
    }
    let rows: Vec<i32> = (y0..=y1)
        .filter(|yy| (x0..=x1).any(|xx| is_color(px(&a, xx, *yy), 0)))
        .collect();
    for w in rows.windows(2) {
        assert_eq!(
            w[1],
            w[0] + 1,
            "a row without the circle between {} and {}",
            w[0],
            w[1]
        );
    }
    // A steep line: every row between its ends has a stroke pixel.
    let steep = vec![(0.0, 0.0), (0.01, 1.0), (1.0, 1.0)];
    let g = Figure::single("steep", "x", "y", vec![Line::new("s", steep, 1)]);
    let (b, rects) = rgb(&g).unwrap();
    let ((x0, x1), (y0, y1)) = rects[0];
    let frame = Frame {
        x: axis(Some((0.0, 1.0)), 0.05),
        y: axis(Some((0.0, 1.0)), 0.05),
        px: (x0, x1),
        py: (y0, y1),
    };
    let (_, ya) = frame.to_px((0.0, 0.0));
    let (_, yb) = frame.to_px((0.0, 1.0));
    for yy in yb..=ya {
        assert!((x0..x0 + 80).any(|xx| is_color(px(&b, xx, yy), 1)), "row {yy}");
    }
}

#[test]
fn the_palette_is_colour_blind_safe_and_used() {
    let lum = |c: RGBColor| {
        let f = |v: u8| {
            let s = v as f64 / 255.0;
            if s <= 0.03928 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            }
        };
        0.2126 * f(c.0) + 0.7152 * f(c.1) + 0.0722 * f(c.2)
    };
    for (k, c) in PALETTE.iter().enumerate() {
        assert_ne!(
            (c.0, c.1, c.2),
            (0xF0, 0xE4, 0x42),
            "Okabe–Ito yellow is invisible on white"
        );
        let contrast = 1.05 / (lum(*c) + 0.05);
        assert!(contrast >= 2.0, "colour {k} has contrast {contrast} on white");
        if k < 4 {
            assert!(contrast >= 2.9, "colour {k}: the first colours are the darkest");
        }
    }
    font();
    let lines: Vec<Line> = (0..3)
        .map(|k| {
            Line::new(
                format!("s{k}"),
                (0..50).map(|i| (i as f64, (k * 10 + i) as f64)).collect(),
                k,
            )
        })
        .collect();
    let f = Figure::single("palette", "x", "y", lines);
    let (rgb, _) = rgb(&f).unwrap();
    for k in 0..3 {
        let c = color(k);
        assert!(
            rgb.chunks(3).any(|p| (p[0], p[1], p[2]) == (c.0, c.1, c.2)),
            "colour {k} is drawn"
        );
    }
    let s = svg(&f).unwrap();
    for k in 0..3 {
        let c = color(k);
        let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        assert!(s.contains(&hex), "{hex} in the SVG");
    }
    // The figure is drawn on white, the same bytes every time.
    assert_eq!(px(&rgb, 2, 2), (255, 255, 255));
    assert_eq!(svg(&f).unwrap(), s);
}

#[test]
fn categories_are_bars_with_their_names_as_ticks() {
    font();
    let f = Figure {
        title: "overshoot".into(),
        xlabel: "controller".into(),
        body: Body::Bars {
            categories: vec!["SMC".into(), "SFIC".into()],
            ylabel: "φ overshoot [%]".into(),
            groups: vec![("rollgen".into(), vec![21.0, 45.8])],
        },
        equal_aspect: false,
        x_range: None,
    };
    let s = svg(&f).unwrap();
    let texts: Vec<&str> = s.lines().map(str::trim).collect();
    let has = |t: &str| texts.contains(&t);
    assert!(has("SMC") && has("SFIC"), "the case names are the ticks");
    assert!(has("21.0") && has("45.8"), "the bars carry their values");
    // No tick between the categories (1.1, 1.2, … of a line through two cases).
    assert!(!has("1.1") && !has("0.5") && !has("1.0"));
    let (rgb, rects) = rgb(&f).unwrap();
    let ((x0, x1), (y0, y1)) = rects[0];
    // Two bars: the blue runs along the row just above the axis.
    let row = y1 - 2;
    let blue: Vec<i32> = (x0..=x1).filter(|x| is_color(px(&rgb, *x, row), 0)).collect();
    let runs = 1 + blue.windows(2).filter(|w| w[1] > w[0] + 1).count();
    assert_eq!(runs, 2, "two bars");
    // The taller bar reaches higher.
    let height = |from: i32, to: i32| {
        (y0..=y1)
            .filter(|y| (from..to).any(|x| is_color(px(&rgb, x, *y), 0)))
            .count()
    };
    let mid = (x0 + x1) / 2;
    assert!(height(mid, x1) > 2 * height(x0, mid) - 10);
}

#[test]
fn plotting_is_total() {
    font();
    let weird = vec![
        Line::new("empty", vec![], 0),
        Line::new("nan", vec![(f64::NAN, f64::NAN); 3], 1),
        Line::new("inf", vec![(0.0, f64::INFINITY), (1.0, f64::NEG_INFINITY)], 2),
        Line::new("huge", vec![(-1e308, 1e308), (1e308, -1e308)], 3),
        Line::new("one", vec![(0.5, 0.5)], 4),
    ];
    for l in weird {
        let f = Figure::single("", "", "", vec![l.clone()]);
        assert!(rgb(&f).is_ok() && svg(&f).is_ok(), "{}", l.label);
    }
    let empty = Figure {
        title: String::new(),
        xlabel: String::new(),
        body: Body::Bars {
            categories: vec![],
            ylabel: String::new(),
            groups: vec![("g".into(), vec![f64::NAN, f64::INFINITY])],
        },
        equal_aspect: false,
        x_range: None,
    };
    assert!(rgb(&empty).is_ok());
    assert!(rgb(&Figure {
        body: Body::Panels(vec![]),
        ..empty
    })
    .is_ok());
}

#[test]
fn segments_are_clipped_to_the_rectangle() {
    let r = ((0.0, 1.0), (0.0, 1.0));
    assert_eq!(
        clip((0.5, 0.5), (0.6, 0.6), r.0, r.1),
        Some(((0.5, 0.5), (0.6, 0.6), false, false))
    );
    assert_eq!(
        clip((-1.0, 0.5), (2.0, 0.5), r.0, r.1),
        Some(((0.0, 0.5), (1.0, 0.5), true, true))
    );
    assert_eq!(clip((2.0, 2.0), (3.0, 3.0), r.0, r.1), None);
    assert_eq!(
        clip((0.5, -1e300), (0.5, 1e300), r.0, r.1),
        Some(((0.5, 0.0), (0.5, 1.0), true, true))
    );
    let frame = Frame {
        x: (0.0, 1.0),
        y: (0.0, 1.0),
        px: (10, 110),
        py: (20, 120),
    };
    let pieces = frame.pieces(&[
        (0.0, 0.0),
        (0.5, 0.5),
        (0.5, 5.0),
        (0.6, 0.5),
        (f64::NAN, 0.0),
        (1.0, 1.0),
    ]);
    assert_eq!(pieces.len(), 2, "{pieces:?}");
    assert_eq!(pieces[0][0], (10, 120));
    assert!(pieces
        .iter()
        .flatten()
        .all(|p| (10..=110).contains(&p.0) && (20..=120).contains(&p.1)));
}

#[test]
fn titles_fit_and_ticks_differ() {
    font();
    let long = "Whipple bicycle at 5 m/s: self-stability over ±10 % in mB, xB, zB, c and λ: roll decays over c and lambda";
    let f = Figure::single(
        long,
        "c",
        "λ",
        vec![Line::new("a", vec![(0.0, 1.5708), (1.0, 1.57081)], 0)],
    );
    let (rgb, _) = rgb(&f).unwrap();
    // Nothing drawn in the outermost columns (the title used to run off the left edge).
    for y in 0..60 {
        for x in (0..6).chain(SIZE.0 as i32 - 6..SIZE.0 as i32) {
            assert_eq!(px(&rgb, x, y), (255, 255, 255), "({x}, {y})");
        }
    }
    let fmt = tick_format((1.5708, 1.57081), 6);
    let ticks: Vec<String> = (0..6).map(|k| fmt(&(1.5708 + 2e-6 * k as f64))).collect();
    let mut uniq = ticks.clone();
    uniq.dedup();
    assert_eq!(uniq.len(), ticks.len(), "{ticks:?}");
    assert_eq!(tick_format((-1.0, 1.0), 8)(&-1e-17), "0.0");
    assert_eq!(tick_format((0.0, 2e6), 8)(&1e6), "1.0e6");
}

//! Pictures of synthetic runs and the helpers behind them.

use super::*;

/// 300 s of synthetic scans at 10 Hz: a restart at 100 s, a gap (both
/// sides invalid) at 150–152 s, the left side invalid now and then.
fn synthetic() -> Vec<SeriesPoint> {
    (0..3000)
        .map(|k| {
            let t = k as f64 * 0.1;
            let in_gap = (150.0..152.0).contains(&t);
            let h = 0.05 * (t * 0.3).sin() as f32;
            SeriesPoint {
                t,
                cte_true: None,
                cte_measured: 0.02 * (t * 0.1).cos() as f32 + 0.01,
                cte_estimate: 0.02 * (t * 0.1).cos() as f32,
                heading_true: None,
                heading_measured: h + 0.01,
                heading_estimate: h,
                valid_left: !in_gap && k % 37 != 0,
                valid_right: !in_gap,
                in_gap,
                restart: k == 1000,
            }
        })
        .collect()
}

#[test]
fn series_alone_draw_strips_of_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("replay.svg");
    write_series(&path, "replay of <robot> & co", &synthetic()).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("replay of &lt;robot&gt; &amp; co"));
    // 300 s in strips of about a minute.
    for k in 1..=5 {
        for part in ["strip", "cte", "heading", "validity"] {
            assert!(svg.contains(&format!("id=\"{part}-{k}\"")), "{part}-{k}");
        }
    }
    assert!(!svg.contains("id=\"strip-6\""));
    // No truth without truth; measurement, estimate, restart mark, gap.
    assert!(!svg.contains("class=\"truth\""));
    assert!(svg.contains("class=\"measured\"") && svg.contains("class=\"estimate\""));
    assert!(svg.contains("class=\"restart\"") && svg.contains("class=\"gapz\""));
    assert!(svg.contains("class=\"inv\""));
    // Decimated: 3000 samples a line, two panels; "x y x y ..." has
    // about two spaces a point.
    let spaces = svg
        .split("class=\"estimate\" d=\"")
        .skip(1)
        .map(|p| p.split('"').next().unwrap().matches(' ').count())
        .sum::<usize>();
    let points = spaces / 2;
    assert!(points > 1000 && points < 2 * POINT_BUDGET, "{points}");
}

#[test]
fn series_to_a_bad_path_is_a_runtime_error() {
    let err = write_series(Path::new("/no/such/dir/x.svg"), "t", &synthetic()).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    assert!(
        err.to_string()
            .starts_with("cannot write /no/such/dir/x.svg: "),
        "{err}"
    );
}

#[test]
fn no_samples_still_make_a_picture() {
    let svg = render_series("empty", &[]);
    assert!(svg.contains("id=\"strip-1\"") && svg.trim_end().ends_with("</svg>"));
}

#[test]
fn straightening_puts_the_rows_of_a_curved_lane_at_their_offsets() {
    let spec = FieldSpec {
        length: 60.0,
        lane_width_sd: 0.0,
        plant_jitter: 0.0,
        curves: vec![row_sim::Curve {
            at: 20.0,
            length: 20.0,
            radius: 8.0,
        }],
        ..Default::default()
    };
    let field = Field::generate(&spec, 5);
    let st = Straightener::new(&field.layout);
    let flat = flatten(&field, &st);
    let half = 0.5 * spec.lane_width;
    let own: Vec<&FlatStalk> = flat.stalks.iter().filter(|k| k.own_row).collect();
    assert!(own.len() > 800);
    for k in own {
        assert!(
            (k.d.abs() - half).abs() < 0.01,
            "stalk at s {} d {}",
            k.s,
            k.d
        );
        assert!((-1.5..64.0).contains(&k.s), "s {}", k.s);
    }
}

#[test]
fn decimation_keeps_extremes_and_ends() {
    let run: Vec<(f64, f64)> = (0..1000)
        .map(|i| (i as f64 * 0.1, if i == 537 { 50.0 } else { (i % 7) as f64 }))
        .collect();
    let d = decimate(&run, 4.0);
    assert!(d.len() <= 2 * 26 + 2, "{}", d.len());
    assert_eq!(d.first(), run.first());
    assert_eq!(d.last(), run.last());
    assert!(d.iter().any(|p| p.1 == 50.0));
    assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
}

#[test]
fn ticks_and_ranges_are_round() {
    assert_eq!(nice_step(36.7, 8.0), 5.0);
    assert!((nice_ceil(0.23) - 0.3).abs() < 1e-12);
    assert!((nice_ceil(13.0) - 15.0).abs() < 1e-9);
    assert_eq!(tick_label(-0.1, 0.1), "\u{2212}0.1");
    assert_eq!(tick_label(0.25, 0.05), "0.25");
    assert_eq!(tick_label(7.5, 2.5), "7.5");
    assert_eq!(tick_label(40.0, 5.0), "40");
    assert_eq!(strips(0.0, 220.0, 40.0).len(), 6);
    assert_eq!(strips(0.0, 10_000.0, 40.0).len(), MAX_STRIPS);
}

#[test]
fn text_is_escaped() {
    assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
}

#[test]
fn a_field_of_several_lanes_is_drawn_whole() {
    let spec = FieldSpec {
        name: "small-field".into(),
        length: 12.0,
        lanes: 3,
        ..row_sim::suite::field_serpentine()
    };
    let options = RunOptions {
        pipeline: row_core::PipelineName::PlEkf,
        seed: 4,
        rate_hz: None,
        speed_mps: None,
        record_trace: true,
    };
    let field = Field::generate(&spec, options.seed);
    let mut path = PathRecorder::default();
    let result = row_sim::run_with(&field, &options, &mut path).unwrap();
    assert!(path.samples.len() as u64 >= result.scans);
    let svg = field_page::render_field(&spec, &options, &result, &path.samples);
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("id=\"overview\"") && svg.contains("id=\"scale\""));
    // Every row of the three lanes (four rows) and their outer neighbours.
    let rows = svg.matches("class=\"rowl\" data-row=").count();
    assert!((4..=8).contains(&rows), "{rows} rows");
    for k in 0..3 {
        assert!(svg.contains(&format!(">lane {k}</text>")), "lane {k}");
    }
    // Two turns: each leaves the rows and comes back (legend marks aside),
    // unless the operator had to step in.
    let starts = svg.matches("class=\"tstart\"").count() - 1;
    let turns = result.turns.done + result.turns.failed;
    assert!(turns >= 1, "{:?}", result.turns);
    assert!(starts >= 2, "{starts} turn starts drawn");
    // Every intervention is marked with its cause and listed.
    assert!(svg.matches("<g class=\"event\"").count() >= result.events.len());
    for (k, e) in result.events.iter().enumerate() {
        assert!(
            svg.contains(&format!("{}: lane ", k + 1)),
            "intervention {k} {e:?} not listed"
        );
    }
    // A close-up of a turn at true scale.
    assert!(svg.contains("id=\"turn-1\""), "no close-up");
}

#[test]
fn turns_are_found_where_the_path_leaves_the_rows() {
    let mk = |t: f64, s: f64, d: f64, restart: bool| field_page::test_point(t, s, d, restart);
    // In lane 0 to 10 m, out into the far headland, back into lane 1; then
    // an intervention in the near headland.
    let mut pts = Vec::new();
    for k in 0..=110 {
        pts.push(mk(k as f64 * 0.1, f64::from(k) * 0.1, 0.0, false));
    }
    pts.push(mk(11.2, 10.4, 0.4, false));
    for k in 0..=20 {
        pts.push(mk(
            12.0 + k as f64 * 0.1,
            10.0 - f64::from(k) * 0.1,
            0.76,
            false,
        ));
    }
    pts.push(mk(20.0, -0.5, 0.76, false));
    pts.push(mk(21.0, 0.5, 1.52, true));
    let turns = field_page::test_turns(&pts, 10.0);
    assert_eq!(turns.len(), 2, "{turns:?}");
    assert!(turns[0].0 && turns[0].1, "far, ended: {turns:?}");
    assert!(!turns[1].0 && !turns[1].1, "near, not ended: {turns:?}");
}

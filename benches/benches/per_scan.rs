//! Per-stage and whole-scan cost of the `pl`, `pl-ekf` and `robust` pipelines.
//!
//! `cargo bench -p rowfollow-benches` — criterion reports the median per call.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use row_core::row_finder::line_fit::LineFit;
use row_core::{
    BeamGeometry, Controller, Ekf, EkfConfig, Estimator, Follower, FollowerConfig, Guidance,
    HistogramRowFinder, Instant, LaneFilter, LaneFilterConfig, ParallelFinderConfig,
    ParallelRowFinder, Pid, PidConfig, PipelineName, RowFinder, RowFinderConfig, RowMeasurement,
    RowState, Scan, SideValidator, VectorFieldConfig, VectorFieldGuidance, UST10LX_BEAMS,
};
use rowfollow_examples::{simulated_scans, SceneKind};

fn scans() -> Vec<(&'static str, Scan<UST10LX_BEAMS>)> {
    SceneKind::ALL
        .iter()
        .map(|k| {
            // The 40th scan: the finder has settled on the earlier ones.
            let ranges = simulated_scans(*k, 40).pop().unwrap();
            (
                k.name(),
                Scan::new(ranges, Instant::ZERO, BeamGeometry::UST10LX),
            )
        })
        .collect()
}

fn stages(c: &mut Criterion) {
    let config = RowFinderConfig::for_lane_width(0.76);
    for (name, scan) in scans() {
        let mut finder: HistogramRowFinder<UST10LX_BEAMS> =
            HistogramRowFinder::new(config).unwrap();
        let prior = finder.find(&scan, 0.0).heading;
        c.bench_function(&format!("{name}/projection+box+histogram"), |b| {
            b.iter(|| finder.project_and_bin(black_box(&scan), black_box(prior)))
        });
        finder.project_and_bin(&scan, prior);
        c.bench_function(&format!("{name}/line fit (both sides, trimmed)"), |b| {
            b.iter(|| {
                (
                    finder.fit_line(black_box(true)),
                    finder.fit_line(black_box(false)),
                )
            })
        });
        let fit: LineFit = finder.fit_line(true).unwrap();
        c.bench_function(&format!("{name}/validation"), |b| {
            b.iter(|| {
                let mut v = SideValidator::default();
                v.judge(black_box(&fit), 1.0, black_box(0.01), 0.0, &config)
            })
        });
        c.bench_function(&format!("{name}/finder (pl measurement)"), |b| {
            b.iter(|| finder.find(black_box(&scan), black_box(prior)))
        });
    }
    let mut ekf = Ekf::new(EkfConfig::default(), RowState::centred(0.76)).unwrap();
    c.bench_function("ekf predict", |b| {
        b.iter(|| ekf.predict(black_box(0.7), black_box(0.01), black_box(0.01)))
    });
    let mut finder: HistogramRowFinder<UST10LX_BEAMS> = HistogramRowFinder::new(config).unwrap();
    let m = finder.find(&scans()[0].1, 0.0);
    ekf.predict(0.7, 0.0, 0.025).unwrap();
    bench_update(c, "ekf update", &ekf, &m);
    let guidance = VectorFieldGuidance::new(VectorFieldConfig::default()).unwrap();
    let state = RowState {
        d_left: 0.3,
        d_right: 0.45,
        heading: 0.02,
    };
    c.bench_function("guidance", |b| {
        b.iter(|| guidance.reference_heading(black_box(&state)))
    });
    let mut pid = Pid::new(PidConfig::default()).unwrap();
    c.bench_function("pid", |b| {
        b.iter(|| pid.update(black_box(0.05), black_box(0.01), black_box(0.025)))
    });
}

/// Benchmarks one update of `filter` with `m`. Each update starts from a
/// copy of the same filter: repeated updates alone would shrink the
/// covariance into denormals and measure those.
fn bench_update<E: Estimator + Clone>(
    c: &mut Criterion,
    name: &str,
    filter: &E,
    m: &RowMeasurement,
) {
    c.bench_function(name, |b| {
        b.iter_batched(
            || filter.clone(),
            |mut e| e.update(black_box(m)),
            BatchSize::SmallInput,
        )
    });
}

/// The `robust` stages: the parallel-rows finder from a settled prior, and
/// the lane filter's prediction and per-side update.
fn robust_stages(c: &mut Criterion) {
    let config = ParallelFinderConfig::for_lane_width(0.76);
    let mut filter = LaneFilter::new(
        LaneFilterConfig::for_lane_width(0.76),
        RowState::centred(0.76),
    )
    .unwrap();
    for (name, scan) in scans() {
        let mut finder: ParallelRowFinder<UST10LX_BEAMS> = ParallelRowFinder::new(config).unwrap();
        let mut prior = RowState::centred(0.76);
        for _ in 0..20 {
            let m = finder.find_with_prior(&scan, &prior);
            prior = m.state();
        }
        c.bench_function(
            &format!("{name}/parallel finder (robust measurement)"),
            |b| b.iter(|| finder.find_with_prior(black_box(&scan), black_box(&prior))),
        );
    }
    c.bench_function("lane filter predict", |b| {
        b.iter(|| filter.predict(black_box(0.7), black_box(0.01), black_box(0.01)))
    });
    let mut finder: ParallelRowFinder<UST10LX_BEAMS> = ParallelRowFinder::new(config).unwrap();
    let m = finder.find_with_prior(&scans()[0].1, &RowState::centred(0.76));
    filter.predict(0.7, 0.0, 0.025).unwrap();
    bench_update(c, "lane filter update", &filter, &m);
}

fn whole_scan(c: &mut Criterion) {
    for &pipeline in PipelineName::ALL {
        for (name, scan) in scans() {
            let mut follower: Follower =
                Follower::for_pipeline(pipeline, &FollowerConfig::for_lane_width(0.76)).unwrap();
            let mut scan = scan.clone();
            let mut t = 0u64;
            c.bench_function(&format!("{name}/whole scan {pipeline}"), |b| {
                b.iter(|| {
                    t += 25_000;
                    let now = Instant::from_micros(t);
                    let _ = follower.on_speed(now, 0.7);
                    let _ = follower.on_yaw_rate(now, 0.0);
                    scan.stamp = now;
                    follower.on_scan(black_box(&scan))
                })
            });
        }
    }
}

criterion_group!(benches, stages, robust_stages, whole_scan);
criterion_main!(benches);

//! Tick-to-speed logic of the hall encoders, on synthetic time stamps.

use row_core::{DriveCommand, Instant};
use row_hal::SkidSteerMixer;
use row_linux::devices::{Side, TickConfig, TickOdometry, TickSpeed};

/// 100 ticks a revolution of a wheel of radius 1/(2π) m: 1 cm a tick.
fn config() -> TickConfig {
    TickConfig {
        ticks_per_rev: 100,
        wheel_radius: 1.0 / core::f32::consts::TAU,
        timeout_us: 250_000,
        min_interval_us: 500,
        window: 4,
    }
}

fn us(t: u64) -> Instant {
    Instant::from_micros(t)
}

#[test]
fn steady_ticks_give_distance_over_time() {
    let mut w = TickSpeed::new(config());
    assert_eq!(w.speed(us(0)), 0.0);
    // 0.5 m/s: a tick every 20 ms.
    for i in 0..10 {
        assert!(w.on_tick(us(1_000_000 + i * 20_000)));
    }
    let last = 1_000_000 + 9 * 20_000;
    assert!(
        (w.speed(us(last)) - 0.5).abs() < 1e-4,
        "{}",
        w.speed(us(last))
    );
    assert!((w.speed(us(last + 15_000)) - 0.5).abs() < 1e-4);
}

/// The speed right after a tick at `t_us`.
fn speed_at_tick(w: &mut TickSpeed, t_us: u64) -> f32 {
    w.on_tick(us(t_us));
    w.speed(us(t_us))
}

#[test]
fn one_tick_is_no_speed_yet() {
    let mut w = TickSpeed::new(config());
    assert_eq!(speed_at_tick(&mut w, 10_000), 0.0);
    assert!((speed_at_tick(&mut w, 30_000) - 0.5).abs() < 1e-4);
}

#[test]
fn speed_decays_without_ticks_and_is_zero_after_the_timeout() {
    let mut w = TickSpeed::new(config());
    for i in 0..4 {
        w.on_tick(us(i * 20_000));
    }
    // 100 ms since the last tick: at most 1 cm / 0.1 s = 0.1 m/s.
    let v = w.speed(us(60_000 + 100_000));
    assert!((v - 0.1).abs() < 1e-4, "{v}");
    assert_eq!(w.speed(us(60_000 + 250_001)), 0.0);
}

#[test]
fn acceleration_is_followed_within_the_window() {
    let mut w = TickSpeed::new(config());
    let mut t = 0;
    for _ in 0..8 {
        t += 50_000; // 0.2 m/s
        w.on_tick(us(t));
    }
    assert!((w.speed(us(t)) - 0.2).abs() < 1e-4);
    for _ in 0..4 {
        t += 10_000; // 1 m/s
        w.on_tick(us(t));
    }
    assert!((w.speed(us(t)) - 1.0).abs() < 1e-3, "{}", w.speed(us(t)));
}

#[test]
fn bounces_and_out_of_order_ticks_are_refused() {
    let mut w = TickSpeed::new(config());
    assert!(w.on_tick(us(100_000)));
    assert!(!w.on_tick(us(100_200)), "bounce within 0.5 ms");
    assert!(!w.on_tick(us(90_000)), "older than the last tick");
    assert!(w.on_tick(us(120_000)));
    assert!((w.speed(us(120_000)) - 0.5).abs() < 1e-4);
}

#[test]
fn a_restart_after_standing_still_ignores_the_pause() {
    let mut w = TickSpeed::new(config());
    w.on_tick(us(0));
    w.on_tick(us(20_000));
    // Stood still for 2 s, then rolls at 0.25 m/s.
    assert_eq!(speed_at_tick(&mut w, 2_020_000), 0.0);
    assert!((speed_at_tick(&mut w, 2_060_000) - 0.25).abs() < 1e-4);
}

#[test]
fn zero_ticks_per_rev_is_no_speed_not_nan() {
    let mut w = TickSpeed::new(TickConfig {
        ticks_per_rev: 0,
        ..config()
    });
    w.on_tick(us(0));
    w.on_tick(us(20_000));
    assert_eq!(w.speed(us(20_000)), 0.0);
}

fn drive(odo: &mut TickOdometry, hz0: f64, hz1: f64, from: u64, to: u64) {
    // Interleaved ticks of wheels 0 and 1.
    let mut events: Vec<(u64, usize)> = Vec::new();
    for (i, hz) in [(0usize, hz0), (1, hz1)] {
        if hz > 0.0 {
            let dt = (1e6 / hz) as u64;
            let mut t = from;
            while t <= to {
                events.push((t, i));
                t += dt;
            }
        }
    }
    events.sort();
    for (t, i) in events {
        odo.on_tick(i, us(t));
    }
}

#[test]
fn forward_speed_is_the_mean_of_the_sides_signed_by_the_command() {
    let mut odo = TickOdometry::new(
        &[Side::Left, Side::Right],
        config(),
        SkidSteerMixer::default(),
    );
    odo.set_command(DriveCommand {
        speed: 0.5,
        yaw_rate: 0.0,
    });
    drive(&mut odo, 40.0, 60.0, 0, 200_000); // 0.4 and 0.6 m/s
    let now = us(200_000);
    assert!((odo.side_speed(Side::Left, now).unwrap() - 0.4).abs() < 1e-3);
    assert!((odo.speed(now) - 0.5).abs() < 1e-3, "{}", odo.speed(now));

    // Spinning left in place: left wheels backwards.
    odo.set_command(DriveCommand {
        speed: 0.0,
        yaw_rate: 2.0,
    });
    let v_left = odo.side_speed(Side::Left, now).unwrap();
    assert!(v_left < 0.0, "{v_left}");

    // Neutral: each side keeps its last direction while coasting.
    odo.set_command(DriveCommand::STOP);
    assert!(odo.side_speed(Side::Left, now).unwrap() < 0.0);
    assert!(odo.side_speed(Side::Right, now).unwrap() > 0.0);

    odo.set_command(DriveCommand {
        speed: -0.3,
        yaw_rate: 0.0,
    });
    assert!((odo.speed(now) + 0.5).abs() < 1e-3);
    odo.reset();
    assert_eq!(odo.speed(now), 0.0);
}

#[test]
fn one_sided_and_multi_wheel_sides() {
    let mut odo = TickOdometry::new(&[Side::Right], config(), SkidSteerMixer::default());
    // Wheel 0 is the only one, on the right.
    drive(&mut odo, 50.0, 0.0, 0, 100_000);
    assert!((odo.speed(us(100_000)) - 0.5).abs() < 1e-3);
    assert_eq!(odo.side_speed(Side::Left, us(100_000)), None);
    assert!(!odo.on_tick(7, us(1)), "no such wheel");

    // Two left wheels, one stalled: the side reports their mean.
    let mut odo = TickOdometry::new(
        &[Side::Left, Side::Left],
        config(),
        SkidSteerMixer::default(),
    );
    drive(&mut odo, 50.0, 0.0, 0, 100_000);
    assert!((odo.speed(us(100_000)) - 0.25).abs() < 1e-3);
}

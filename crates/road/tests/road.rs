use road::{iso, BumpSide, Kind, Road, RoadParams};

fn iso_params(class: u32, seed: u64) -> RoadParams {
    RoadParams {
        kind: Kind::Iso8608,
        iso_class: class,
        seed,
        ..RoadParams::default()
    }
}

fn bump_params() -> RoadParams {
    RoadParams {
        kind: Kind::Bump,
        bump_height: 0.05,
        bump_length: 0.5,
        bump_x0: 10.0,
        ..RoadParams::default()
    }
}

// ---------------------------------------------------------------- determinism

#[test]
fn same_seed_same_profile_different_seed_different() {
    let a = Road::new(iso_params(3, 7)).unwrap();
    let b = Road::new(iso_params(3, 7)).unwrap();
    let c = Road::new(iso_params(3, 8)).unwrap();
    assert_eq!(a, b);
    let mut differs = 0;
    for i in 0..2000 {
        let t = 0.5 + i as f64 * 0.013;
        let (za, zb, zc) = (a.heights(t), b.heights(t), c.heights(t));
        for j in 0..4 {
            assert_eq!(za[j].to_bits(), zb[j].to_bits());
            if (za[j] - zc[j]).abs() > 1e-6 {
                differs += 1;
            }
        }
    }
    assert!(
        differs > 7000,
        "seeds 7 and 8 differ at only {differs} points"
    );
}

#[test]
fn left_and_right_tracks_are_independent() {
    let r = Road::new(RoadParams {
        fade_in: 0.0,
        ..iso_params(2, 3)
    })
    .unwrap();
    let (mut sll, mut srr, mut slr) = (0.0, 0.0, 0.0);
    let n = 100_000;
    for i in 0..n {
        let [l, rt] = r.tracks_at(i as f64 * 0.2);
        sll += l * l;
        srr += rt * rt;
        slr += l * rt;
    }
    let corr = slr / (sll * srr).sqrt();
    assert!(corr.abs() < 0.2, "left/right correlation {corr}");
}

// ---------------------------------------------------------------- ISO 8608

#[test]
fn reference_psd_values_of_the_classes() {
    let table = [
        16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
    ];
    for (k, &g) in table.iter().enumerate() {
        let rel = (iso::gd_n0(k as u32) - g * 1e-6).abs() / (g * 1e-6);
        assert!(rel < 1e-15, "class {k}");
        assert_eq!(iso::psd(k as u32, iso::N0), iso::gd_n0(k as u32));
        // waviness 2: a decade up in n is 100 times less PSD
        let r = iso::psd(k as u32, 1.0) / iso::psd(k as u32, 0.1);
        assert!((r - 0.01).abs() < 1e-15);
    }
}

/// Sample variance of the left and right tracks over [x0, x0 + len].
fn sample_variance(r: &Road, x0: f64, len: f64, dx: f64) -> [f64; 2] {
    let n = (len / dx) as usize;
    let mut s = [0.0; 2];
    let mut s2 = [0.0; 2];
    for i in 0..n {
        let z = r.tracks_at(x0 + i as f64 * dx);
        for j in 0..2 {
            s[j] += z[j];
            s2[j] += z[j] * z[j];
        }
    }
    let nf = n as f64;
    [0, 1].map(|j| s2[j] / nf - (s[j] / nf).powi(2))
}

#[test]
fn variance_matches_psd_integral_over_the_band() {
    for (class, seed, n_min, n_max, harmonics) in [
        (2, 1, 0.011, 2.83, 100),
        (4, 99, 0.05, 5.0, 150),
        (0, 12345, 0.02, 1.0, 60),
    ] {
        let p = RoadParams {
            n_min,
            n_max,
            harmonics,
            ..iso_params(class, seed)
        };
        let r = Road::new(p.clone()).unwrap();
        let exact = iso::band_variance(class, n_min, n_max);
        // by construction the cosines carry the band integral exactly
        assert!((r.variance() - exact).abs() < 1e-12 * exact);
        // and a long sampled profile shows it (past the fade-in)
        let v = sample_variance(&r, p.fade_in, 20_000.0, 0.1);
        for (j, vj) in v.iter().enumerate() {
            let rel = (vj - exact) / exact;
            assert!(
                rel.abs() < 0.03,
                "class {class} track {j}: variance {vj:e} vs PSD integral {exact:e} ({rel:+.4})"
            );
        }
    }
}

#[test]
fn each_class_has_twice_the_rms_of_the_previous() {
    let rms = |k: u32| {
        let r = Road::new(iso_params(k, 5)).unwrap();
        let s: f64 = (0..5000)
            .map(|i| r.tracks_at(10.0 + i as f64 * 0.37)[0].powi(2))
            .sum();
        ((s / 5000.0).sqrt(), r.variance())
    };
    for k in 0..7 {
        let (r0, v0) = rms(k);
        let (r1, v1) = rms(k + 1);
        assert!((r1 / r0 - 2.0).abs() < 1e-12, "class {k}: {}", r1 / r0);
        assert!((v1 / v0 - 4.0).abs() < 1e-12);
    }
}

#[test]
fn random_road_fades_in_continuously() {
    let r = Road::new(iso_params(5, 2)).unwrap();
    assert_eq!(r.tracks_at(0.0), [0.0, 0.0]);
    assert_eq!(r.tracks_at(-1.0), [0.0, 0.0]);
    let dx = 1e-4;
    let mut prev = r.tracks_at(0.0);
    let mut x = dx;
    while x < 10.0 {
        let z = r.tracks_at(x);
        for j in 0..2 {
            assert!((z[j] - prev[j]).abs() < 1e-3, "jump at x = {x}");
        }
        prev = z;
        x += dx;
    }
}

// ---------------------------------------------------------------- wheelbase delay

#[test]
fn rear_is_front_delayed_by_wheelbase_over_speed() {
    for p in [bump_params(), iso_params(3, 11)] {
        // exactly representable: v = 16 m/s, a + b = 4 m, delay 0.25 s
        let exact = Road::new(RoadParams {
            v: 16.0,
            wheelbase: 4.0,
            ..p.clone()
        })
        .unwrap();
        for i in 0..4096 {
            let t = i as f64 / 256.0;
            let now = exact.heights(t);
            let before = exact.heights(t - 0.25);
            assert_eq!(now[2].to_bits(), before[0].to_bits(), "t = {t}");
            assert_eq!(now[3].to_bits(), before[1].to_bits(), "t = {t}");
        }
        // any speed and wheelbase, and in distance exactly
        let r = Road::new(RoadParams {
            v: 23.7,
            wheelbase: 3.1,
            ..p
        })
        .unwrap();
        let delay = 3.1 / 23.7;
        for i in 0..4000 {
            let t = i as f64 * 0.00731;
            let now = r.heights(t);
            let before = r.heights(t - delay);
            assert!((now[2] - before[0]).abs() < 1e-9);
            assert!((now[3] - before[1]).abs() < 1e-9);
            let x = 23.7 * t;
            let d = r.heights_at_distance(x);
            let f = r.heights_at_distance(x - 3.1);
            assert_eq!([d[2], d[3]], [f[0], f[1]]);
            if t < delay {
                assert_eq!([now[2], now[3]], [0.0, 0.0], "rear before the road");
            }
        }
    }
}

// ---------------------------------------------------------------- square wave

fn square(h: f64, f: f64, alpha: f64, beta: f64) -> Road {
    Road::new(RoadParams {
        kind: Kind::SquareWave,
        h,
        f,
        alpha_deg: alpha,
        beta_deg: beta,
        ..RoadParams::default()
    })
    .unwrap()
}

#[test]
fn square_wave_at_zero_is_right_continuous() {
    let r = square(0.08, 9.67, 0.0, 180.0);
    // sq(0) = +h, sq(pi) takes the following interval: -h
    assert_eq!(r.heights(0.0), [0.08, 0.08, -0.08, -0.08]);
    let r = square(0.08, 9.67, 90.0, 180.0);
    assert_eq!(r.heights(0.0), [0.08, 0.08, -0.08, -0.08]);
    let r = square(0.08, 9.67, 270.0, 0.0);
    assert_eq!(r.heights(0.0), [0.08, -0.08, 0.08, -0.08]);
}

#[test]
fn square_wave_is_sgn_sin_between_edges() {
    let (h, f) = (0.08, 9.67);
    for (alpha, beta) in [(0.0, 180.0), (37.0, 112.0), (-50.0, 400.0), (90.0, 90.0)] {
        let r = square(h, f, alpha, beta);
        let psi = [0.0, alpha, beta, alpha + beta].map(|d: f64| d.to_radians());
        for i in 0..20_000 {
            let t = -0.3 + i as f64 * 1.3e-4;
            let z = r.heights(t);
            for j in 0..4 {
                let s = (2.0 * std::f64::consts::PI * f * t + psi[j]).sin();
                if s.abs() > 1e-6 {
                    assert_eq!(z[j], h * s.signum(), "t = {t}, corner {j}");
                }
            }
        }
    }
}

#[test]
fn square_wave_edges_closed_form_and_consistent() {
    let (h, f, alpha, beta) = (0.08, 9.67, 37.0, 112.0);
    let r = square(h, f, alpha, beta);
    let d = [0.0, alpha, beta, alpha + beta].map(|x: f64| x / 180.0);
    let edges = r.edges_between(0.0, 2.0);
    // 2 f edges per second per corner, (0, 2]: about 4 f each
    for (j, &dj) in d.iter().enumerate() {
        let e: Vec<_> = edges.iter().filter(|e| e.corner == j).collect();
        assert!((e.len() as f64 - 4.0 * f).abs() <= 1.0);
        for w in e.windows(2) {
            assert_eq!(w[1].n, w[0].n + 1);
        }
        for e in &e {
            assert_eq!(e.t, (e.n as f64 - dj) / (2.0 * f), "edge formula");
            assert!(e.t > 0.0 && e.t <= 2.0);
            // at the edge: the value after; just before: the other one
            let now = r.heights(e.t)[j];
            assert_eq!(now, e.value);
            assert_eq!(r.heights(e.t.next_down())[j], -e.value);
        }
    }
    assert!(edges.windows(2).all(|w| w[0].t <= w[1].t), "sorted");
    // consecutive windows partition the edges: (t0, t1] + (t1, t2]
    let t_mid = edges[17].t;
    let mut joined = r.edges_between(0.0, t_mid);
    assert_eq!(joined.last().unwrap().t, t_mid);
    joined.extend(r.edges_between(t_mid, 2.0));
    assert_eq!(joined, edges);
    // no edge in an empty or reversed window
    assert!(r.edges_between(1.0, 1.0).is_empty());
    assert!(r.edges_between(1.0, 0.5).is_empty());
    // every change of height between samples is an edge
    let mut prev = r.heights(0.0);
    for i in 1..=20_000 {
        let t = i as f64 * 1e-4;
        let z = r.heights(t);
        for j in 0..4 {
            if z[j] != prev[j] {
                let t0 = (i - 1) as f64 * 1e-4;
                let n = r
                    .edges_between(t0, t)
                    .iter()
                    .filter(|e| e.corner == j)
                    .count();
                assert_eq!(n % 2, 1, "change without edge at t = {t}");
            }
        }
        prev = z;
    }
}

#[test]
fn other_kinds_report_no_edges() {
    assert!(Road::new(bump_params())
        .unwrap()
        .edges_between(0.0, 10.0)
        .is_empty());
    assert!(Road::new(iso_params(0, 0))
        .unwrap()
        .edges_between(0.0, 10.0)
        .is_empty());
}

// ---------------------------------------------------------------- bump

#[test]
fn bump_shape() {
    let p = bump_params();
    let r = Road::new(p.clone()).unwrap();
    let (x0, len, hb) = (p.bump_x0, p.bump_length, p.bump_height);
    let peak = r.tracks_at(x0 + len / 2.0);
    assert!((peak[0] - hb).abs() < 1e-15 && peak == [peak[0], peak[0]]);
    for x in [
        -5.0,
        0.0,
        5.0,
        x0 - 1e-9,
        x0,
        x0 + len,
        x0 + len + 1e-9,
        100.0,
    ] {
        assert!(r.tracks_at(x)[0].abs() < 1e-15, "x = {x}");
    }
    // continuous with a continuous slope, never above the peak or below 0
    let dx = 1e-5;
    let mut prev = r.tracks_at(x0 - 0.1)[0];
    let mut prev_slope = 0.0;
    let mut x = x0 - 0.1 + dx;
    while x < x0 + len + 0.1 {
        let z = r.tracks_at(x)[0];
        assert!((0.0..=hb).contains(&z));
        let slope = (z - prev) / dx;
        assert!((z - prev).abs() < 1e-5, "jump at x = {x}");
        assert!((slope - prev_slope).abs() < 1e-2, "kink at x = {x}");
        prev = z;
        prev_slope = slope;
        x += dx;
    }
    // on one track only, when asked
    let left = Road::new(RoadParams {
        bump_side: BumpSide::Left,
        ..p.clone()
    })
    .unwrap();
    assert_eq!(left.tracks_at(x0 + len / 2.0), [peak[0], 0.0]);
    let right = Road::new(RoadParams {
        bump_side: BumpSide::Right,
        ..p
    })
    .unwrap();
    assert_eq!(right.tracks_at(x0 + len / 2.0), [0.0, peak[0]]);
}

#[test]
fn bump_reaches_front_then_rear_at_the_right_times() {
    let p = RoadParams {
        v: 10.0,
        wheelbase: 3.0,
        ..bump_params()
    };
    let r = Road::new(p).unwrap();
    // peak under the front wheels at t = (10 + 0.25) / 10, rear 0.3 s later
    let z = r.heights(1.025);
    assert!((z[0] - 0.05).abs() < 1e-12 && (z[1] - 0.05).abs() < 1e-12);
    assert_eq!([z[2], z[3]], [0.0, 0.0]);
    let z = r.heights(1.325);
    assert!((z[2] - 0.05).abs() < 1e-12 && (z[3] - 0.05).abs() < 1e-12);
    assert_eq!([z[0], z[1]], [0.0, 0.0]);
}

// ---------------------------------------------------------------- validation

#[test]
fn invalid_parameters_are_refused_by_name() {
    let d = RoadParams::default;
    let cases: Vec<(&str, RoadParams)> = vec![
        ("road_h", RoadParams { h: f64::NAN, ..d() }),
        ("road_f", RoadParams { f: 0.0, ..d() }),
        (
            "road_f",
            RoadParams {
                f: f64::INFINITY,
                ..d()
            },
        ),
        (
            "road_alpha",
            RoadParams {
                alpha_deg: f64::INFINITY,
                ..d()
            },
        ),
        (
            "road_beta",
            RoadParams {
                beta_deg: f64::NAN,
                ..d()
            },
        ),
        (
            "bump_height",
            RoadParams {
                bump_height: f64::NAN,
                ..d()
            },
        ),
        (
            "bump_length",
            RoadParams {
                bump_length: 0.0,
                ..d()
            },
        ),
        (
            "bump_x0",
            RoadParams {
                bump_x0: -1.0,
                ..d()
            },
        ),
        (
            "iso_class",
            RoadParams {
                iso_class: 8,
                ..d()
            },
        ),
        ("n_min", RoadParams { n_min: 0.0, ..d() }),
        (
            "n_max",
            RoadParams {
                n_max: 0.011,
                ..d()
            },
        ),
        (
            "n_max",
            RoadParams {
                n_max: f64::INFINITY,
                ..d()
            },
        ),
        (
            "harmonics",
            RoadParams {
                harmonics: 0,
                ..d()
            },
        ),
        (
            "harmonics",
            RoadParams {
                harmonics: road::MAX_HARMONICS + 1,
                ..d()
            },
        ),
        (
            "fade_in",
            RoadParams {
                fade_in: -0.1,
                ..d()
            },
        ),
        ("v", RoadParams { v: 0.0, ..d() }),
        ("v", RoadParams { v: -3.0, ..d() }),
        (
            "wheelbase",
            RoadParams {
                wheelbase: 0.0,
                ..d()
            },
        ),
        (
            "track",
            RoadParams {
                track: f64::NAN,
                ..d()
            },
        ),
    ];
    for (name, p) in cases {
        for kind in [Kind::SquareWave, Kind::Bump, Kind::Iso8608] {
            let err = Road::new(RoadParams { kind, ..p.clone() }).unwrap_err();
            assert_eq!(err.name, name);
            assert!(err.to_string().starts_with(name), "{err}");
        }
    }
    for kind in [Kind::SquareWave, Kind::Bump, Kind::Iso8608] {
        assert!(Road::new(RoadParams { kind, ..d() }).is_ok());
    }
}

/// The analytic rates against central differences of the heights (an
/// independent check of the derivative formulas, fade-in included).
#[test]
fn rates_are_the_time_derivative_of_the_heights() {
    let mut bump = bump_params();
    bump.bump_side = BumpSide::Left;
    for p in [iso_params(4, 7), bump] {
        let r = Road::new(p).unwrap();
        let dt = 1e-6;
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for i in 0..4000 {
            let t = 0.0007 + i as f64 * 0.00123;
            let (a, b) = (r.heights(t - dt), r.heights(t + dt));
            let rate = r.rates(t);
            for j in 0..4 {
                let fd = (b[j] - a[j]) / (2.0 * dt);
                worst = worst.max((fd - rate[j]).abs());
                scale = scale.max(rate[j].abs());
            }
        }
        assert!(scale > 1e-3, "the profile moves: max rate {scale}");
        assert!(
            worst < 1e-6 * scale.max(1.0),
            "rates differ from central differences by {worst:e} (max rate {scale})"
        );
    }
    let sq = square(0.08, 9.67, 0.0, 180.0);
    assert_eq!(sq.rates(0.3), [0.0; 4]);
}

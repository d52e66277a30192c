//! The link model against tc-netem's semantics and its own statistics.

use netem::{
    Delay, Distribution, DropCause, Duplicate, Fate, HOLD_UNTIL_UP, LinkProfile, Loss, NetemLink,
    Order, Outage, OutageMode, Rate, Reorder, SampleInfo, link_key,
};

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;

fn sample(seq: u64, sent_ns: u64) -> SampleInfo {
    SampleInfo {
        seq,
        sent_ns,
        bytes: 100,
    }
}

/// The fates of samples `0..n`, one every `spacing_ns`.
fn fates(profile: &LinkProfile, key: u64, n: u64, spacing_ns: u64) -> Vec<Fate> {
    let mut link = NetemLink::new(profile.clone(), key);
    (0..n)
        .map(|i| link.decide(&sample(i, i * spacing_ns)))
        .collect()
}

fn release(fate: Fate) -> u64 {
    match fate {
        Fate::Deliver { at_ns, .. } => at_ns,
        Fate::Drop(cause) => panic!("dropped ({cause:?})"),
    }
}

fn delay(base_s: f64, jitter_s: f64, distribution: Distribution) -> Option<Delay> {
    Some(Delay {
        base_s,
        jitter_s,
        distribution,
        correlation: 0.0,
    })
}

/// Mean and standard deviation.
fn moments(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Delays (ms) of samples `0..n` sent 1 ms apart on an `Order::Any` link.
fn delays_ms(delay: Delay, n: u64) -> Vec<f64> {
    let profile = LinkProfile {
        delay: Some(delay),
        order: Order::Any,
        ..LinkProfile::default()
    };
    let fates = fates(&profile, 11, n, MS);
    (0..n)
        .map(|i| (release(fates[i as usize]) - i * MS) as f64 / MS as f64)
        .collect()
}

fn everything() -> LinkProfile {
    LinkProfile {
        delay: Some(Delay {
            base_s: 0.02,
            jitter_s: 0.005,
            distribution: Distribution::Normal,
            correlation: 0.3,
        }),
        loss: Some(Loss::GilbertElliott {
            p: 0.05,
            r: 0.3,
            loss_bad: 0.9,
            loss_good: 0.01,
        }),
        duplicate: Some(Duplicate { p: 0.05 }),
        reorder: Some(Reorder { p: 0.1, gap: 3 }),
        order: Order::Fifo,
        rate: Some(Rate {
            bytes_per_s: 1e6,
            queue_bytes: Some(20_000),
        }),
        outage: Some(Outage::Flapping {
            period_s: 2.0,
            down_fraction: 0.1,
            mode: OutageMode::Hold,
        }),
    }
}

#[test]
fn perfect_link_delivers_at_send_time() {
    for (i, fate) in fates(&LinkProfile::default(), 1, 1000, 3 * MS)
        .into_iter()
        .enumerate()
    {
        let expected = Fate::Deliver {
            at_ns: i as u64 * 3 * MS,
            duplicate_at_ns: None,
        };
        assert_eq!(fate, expected);
    }
}

#[test]
fn same_key_gives_same_fates_and_another_key_others() {
    let profile = everything();
    assert_eq!(profile.validate(), vec![]);
    let run = |key| {
        let mut link = NetemLink::new(profile.clone(), key);
        (0..10_000u64)
            .map(|i| {
                link.decide(&SampleInfo {
                    seq: i + i / 10, // a gap after every 10th sample
                    sent_ns: i * MS,
                    bytes: 100 + i * 37 % 1900,
                })
            })
            .collect::<Vec<_>>()
    };
    let key = link_key(42, "fleetlab/drone-1/cmd", "mission-server", "drone-1");
    let first = run(key);
    assert_eq!(first, run(key));
    let other = run(key ^ 1);
    let differing = first.iter().zip(&other).filter(|(a, b)| a != b).count();
    assert!(differing > 5_000, "only {differing} of 10000 fates differ");
    // The profile's features all show up.
    let count = |f: &dyn Fn(&Fate) -> bool| first.iter().filter(|fate| f(fate)).count();
    assert!(count(&|f| matches!(f, Fate::Drop(DropCause::Loss))) > 100);
    assert!(count(&|f| matches!(f, Fate::Drop(DropCause::QueueFull))) > 10);
    assert!(
        count(&|f| matches!(
            f,
            Fate::Deliver {
                duplicate_at_ns: Some(_),
                ..
            }
        )) > 100
    );
}

#[test]
fn skipped_seqs_advance_the_chains() {
    // A link that sees only some seqs decides those exactly as one that sees them all.
    let profile = LinkProfile {
        delay: Some(Delay {
            base_s: 0.05,
            jitter_s: 0.01,
            distribution: Distribution::Normal,
            correlation: 0.8,
        }),
        loss: Some(Loss::GilbertElliott {
            p: 0.05,
            r: 0.2,
            loss_bad: 0.8,
            loss_good: 0.02,
        }),
        order: Order::Any,
        ..LinkProfile::default()
    };
    let all = fates(&profile, 5, 30_000, MS);
    let mut sparse = NetemLink::new(profile, 5);
    let mut seq = 0;
    let mut compared = 0;
    while seq < 30_000 {
        assert_eq!(
            sparse.decide(&sample(seq, seq * MS)),
            all[seq as usize],
            "seq {seq}"
        );
        compared += 1;
        seq += 1 + seq * 7 % 40;
    }
    assert!(compared > 1000);
}

#[test]
fn bernoulli_loss_rate_is_p() {
    let profile = LinkProfile {
        loss: Some(Loss::Bernoulli { p: 0.2 }),
        ..LinkProfile::default()
    };
    let n = 100_000;
    let fates = fates(&profile, 3, n, MS);
    assert!(
        fates
            .iter()
            .all(|f| matches!(f, Fate::Drop(DropCause::Loss) | Fate::Deliver { .. }))
    );
    let lost = fates.iter().filter(|f| matches!(f, Fate::Drop(_))).count() as f64 / n as f64;
    let sigma = (0.2 * 0.8 / n as f64).sqrt();
    assert!((lost - 0.2).abs() < 4.0 * sigma, "loss {lost}");
}

#[test]
fn gilbert_elliott_stationary_loss_and_burst_length() {
    let (p, r) = (0.01, 0.3);
    let profile = LinkProfile {
        loss: Some(Loss::GilbertElliott {
            p,
            r,
            loss_bad: 1.0,
            loss_good: 0.0,
        }),
        ..LinkProfile::default()
    };
    let n = 1_000_000;
    let lost: Vec<bool> = fates(&profile, 9, n, MS)
        .iter()
        .map(|f| matches!(f, Fate::Drop(DropCause::Loss)))
        .collect();
    let rate = lost.iter().filter(|&&l| l).count() as f64 / n as f64;
    // Markov-correlated samples: σ ≈ sqrt(π(1-π)/n · (1+λ)/(1-λ)), λ = 1-p-r, ≈ 0.0004.
    assert!((rate - p / (p + r)).abs() < 0.002, "loss {rate}");
    let bursts = lost.windows(2).filter(|w| !w[0] && w[1]).count() as f64;
    let mean_burst = lost.iter().filter(|&&l| l).count() as f64 / bursts;
    // ~9700 geometric bursts of mean 1/r and σ sqrt(1-r)/r: standard error ≈ 0.03.
    assert!(
        (mean_burst - 1.0 / r).abs() < 0.15,
        "mean burst {mean_burst}"
    );
}

#[test]
fn gilbert_elliott_starts_good_and_loses_by_the_state_before_the_transition() {
    let lost = |p, r, loss_bad, loss_good| -> Vec<bool> {
        let profile = LinkProfile {
            loss: Some(Loss::GilbertElliott {
                p,
                r,
                loss_bad,
                loss_good,
            }),
            ..LinkProfile::default()
        };
        fates(&profile, 1, 100, MS)
            .iter()
            .map(|f| matches!(f, Fate::Drop(_)))
            .collect()
    };
    // Good → bad at once, never back: only the first sample (good) gets through.
    let always_bad = lost(1.0, 0.0, 1.0, 0.0);
    assert!(!always_bad[0] && always_bad[1..].iter().all(|&l| l));
    // Alternating states, losing only in the good one: the even samples.
    let alternating = lost(1.0, 1.0, 0.0, 1.0);
    assert!(
        alternating
            .iter()
            .enumerate()
            .all(|(i, &l)| l == (i % 2 == 0))
    );
}

#[test]
fn fixed_delay_is_exact() {
    let profile = LinkProfile {
        delay: delay(1.5, 0.0, Distribution::Uniform),
        ..LinkProfile::default()
    };
    let mut link = NetemLink::new(profile, 2);
    for i in 0..10_000 {
        let sent_ns = i * 7_777_777 + i % 3;
        let fate = link.decide(&sample(i, sent_ns));
        let expected = Fate::Deliver {
            at_ns: sent_ns + 1_500_000_000,
            duplicate_at_ns: None,
        };
        assert_eq!(fate, expected);
    }
}

#[test]
fn uniform_jitter_stays_in_bounds_and_only_any_reorders() {
    let profile = |order| LinkProfile {
        delay: delay(0.05, 0.01, Distribution::Uniform),
        order,
        ..LinkProfile::default()
    };
    let n = 20_000;
    for order in [Order::Fifo, Order::Any] {
        let releases: Vec<u64> = fates(&profile(order), 4, n, MS)
            .into_iter()
            .map(release)
            .collect();
        let delays: Vec<u64> = (0..n).map(|i| releases[i as usize] - i * MS).collect();
        assert!(delays.iter().all(|d| (40 * MS..=60 * MS).contains(d)));
        let reordered = releases.windows(2).filter(|w| w[1] < w[0]).count();
        match order {
            Order::Fifo => assert_eq!(reordered, 0),
            Order::Any => {
                assert!(reordered > 1000, "{reordered}");
                // Uncorrelated uniform jitter spans the whole ±10 ms.
                assert!(*delays.iter().min().unwrap() < 40 * MS + MS / 10);
                assert!(*delays.iter().max().unwrap() > 60 * MS - MS / 10);
            }
        }
    }
}

#[test]
fn normal_jitter_has_sigma_of_the_jitter() {
    let delays = delays_ms(delay(0.1, 0.01, Distribution::Normal).unwrap(), 50_000);
    let (mean, sd) = moments(&delays);
    assert!((mean - 100.0).abs() < 0.2, "mean {mean} ms");
    assert!((sd - 10.0).abs() < 0.2, "σ {sd} ms");
    // netem's tables stop at ±4σ.
    assert!(delays.iter().all(|d| (60.0..=140.0).contains(d)));
    let beyond_2_sigma = delays.iter().filter(|d| (*d - 100.0).abs() > 20.0).count();
    // 4.55 % of 50000 = 2275, σ ≈ 47.
    assert!((2085..2465).contains(&beyond_2_sigma), "{beyond_2_sigma}");
}

#[test]
fn pareto_jitter_is_skewed_and_capped_like_netem_tables() {
    let mut delays = delays_ms(delay(0.1, 0.01, Distribution::Pareto).unwrap(), 50_000);
    // netem's table: (Pareto(shape 3) − 1.5) · 4/3 in units of the jitter, capped at 4.
    assert!(delays.iter().all(|d| (93.33..=140.0).contains(d)));
    let (mean, _) = moments(&delays);
    // The cap takes (4/3)·E[(X − 4.5)⁺] = 0.0329 jitters off the mean.
    assert!((mean - 99.671).abs() < 0.25, "mean {mean} ms");
    delays.sort_by(f64::total_cmp);
    let median = delays[delays.len() / 2];
    let expected_median = 100.0 + 10.0 * (2f64.powf(1.0 / 3.0) - 1.5) * 4.0 / 3.0;
    assert!((median - expected_median).abs() < 0.3, "median {median} ms");
    let capped = delays.iter().filter(|&&d| d == 140.0).count() as f64 / 50_000.0;
    assert!((capped - 4.5f64.powi(-3)).abs() < 0.003, "capped {capped}"); // P(X > 4.5)

    let delays = delays_ms(
        delay(0.1, 0.01, Distribution::ParetoNormal).unwrap(),
        50_000,
    );
    let (mean, sd) = moments(&delays);
    assert!((mean - 100.0).abs() < 0.5, "mean {mean} ms");
    // σ of (N + 3·P)/4 with P's σ = 4/3·√(3/4) ≈ 1.155 and N, P comonotone: ≈ 1.1.
    assert!((8.0..12.0).contains(&sd), "σ {sd} ms");
    assert!(delays.iter().all(|d| (60.0..=140.0).contains(d)));
}

#[test]
fn correlation_follows_netems_approximation() {
    let lag1 = |values: &[f64]| {
        let (mean, sd) = moments(values);
        let cov = values
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (values.len() - 2) as f64;
        cov / (sd * sd)
    };
    let correlated = |correlation| Delay {
        correlation,
        ..delay(0.05, 0.01, Distribution::Uniform).unwrap()
    };
    let fresh = delays_ms(correlated(0.0), 20_000);
    let sticky = delays_ms(correlated(0.9), 20_000);
    assert!(lag1(&fresh).abs() < 0.03, "{}", lag1(&fresh));
    // next = (1 − ρ)·fresh + ρ·last is an AR(1) with coefficient ρ...
    assert!((lag1(&sticky) - 0.9).abs() < 0.03, "{}", lag1(&sticky));
    // ...whose variance shrinks by (1 − ρ)/(1 + ρ): σ ≈ 0.23 of the uncorrelated one.
    let ratio = moments(&sticky).1 / moments(&fresh).1;
    assert!((ratio - (0.1f64 / 1.9).sqrt()).abs() < 0.03, "{ratio}");
}

#[test]
fn rate_serialises_samples_then_delays_them() {
    let profile = |base_s| LinkProfile {
        delay: delay(base_s, 0.0, Distribution::Uniform),
        rate: Some(Rate {
            bytes_per_s: 1e6,
            queue_bytes: None,
        }),
        ..LinkProfile::default()
    };
    for base_ns in [0, 10 * MS] {
        let mut link = NetemLink::new(profile(base_ns as f64 / S as f64), 1);
        for i in 0..5 {
            let fate = link.decide(&SampleInfo {
                seq: i,
                sent_ns: 0,
                bytes: 300_000,
            });
            assert_eq!(release(fate), (i + 1) * 300 * MS + base_ns);
        }
        // An idle link serialises at once.
        let later = SampleInfo {
            seq: 5,
            sent_ns: 10 * S,
            bytes: 300_000,
        };
        assert_eq!(release(link.decide(&later)), 10 * S + 300 * MS + base_ns);
    }
}

#[test]
fn rate_queue_overflow_drops_without_occupying_the_link() {
    let profile = LinkProfile {
        rate: Some(Rate {
            bytes_per_s: 1e6,
            queue_bytes: Some(1_000_000),
        }),
        ..LinkProfile::default()
    };
    let mut link = NetemLink::new(profile, 1);
    let mut send = |seq, sent_ns| {
        link.decide(&SampleInfo {
            seq,
            sent_ns,
            bytes: 300_000,
        })
    };
    let burst: Vec<Fate> = (0..10).map(|seq| send(seq, 0)).collect();
    let full = Fate::Drop(DropCause::QueueFull);
    assert_eq!(burst.iter().filter(|&&f| f == full).count(), 7);
    let delivered: Vec<u64> = burst[..3].iter().map(|&f| release(f)).collect();
    assert_eq!(delivered, [300 * MS, 600 * MS, 900 * MS]);
    // At 0.3 s, 600 kB wait: 300 kB more fit, and go after them (not after the drops).
    assert_eq!(release(send(10, 300 * MS)), 1200 * MS);
    assert_eq!(send(11, 300 * MS), full);
}

#[test]
fn duplicates_at_rate_p_with_their_own_delay() {
    let profile = |order| LinkProfile {
        delay: delay(0.01, 0.005, Distribution::Uniform),
        duplicate: Some(Duplicate { p: 0.1 }),
        order,
        ..LinkProfile::default()
    };
    let n = 100_000;
    let copies = |order| -> Vec<(u64, u64)> {
        fates(&profile(order), 8, n, MS)
            .into_iter()
            .filter_map(|fate| match fate {
                Fate::Deliver {
                    at_ns,
                    duplicate_at_ns: Some(copy_ns),
                } => Some((at_ns, copy_ns)),
                _ => None,
            })
            .collect()
    };
    let fifo = copies(Order::Fifo);
    let share = fifo.len() as f64 / n as f64;
    assert!(
        (share - 0.1).abs() < 4.0 * (0.09 / n as f64).sqrt(),
        "{share}"
    );
    assert!(fifo.iter().all(|(original, copy)| copy >= original));
    let any = copies(Order::Any);
    let own_delay = any
        .iter()
        .filter(|(original, copy)| original != copy)
        .count();
    assert!(own_delay as f64 > 0.99 * any.len() as f64);
    assert!(any.iter().any(|(original, copy)| copy < original));
}

#[test]
fn reorder_sends_selected_samples_at_once() {
    let profile = |p, gap| LinkProfile {
        delay: delay(0.01, 0.0, Distribution::Uniform),
        reorder: Some(Reorder { p, gap }),
        ..LinkProfile::default()
    };
    let immediate = |p, gap, n| -> Vec<bool> {
        fates(&profile(p, gap), 6, n, MS)
            .into_iter()
            .enumerate()
            .map(|(i, fate)| {
                let at = release(fate) - i as u64 * MS;
                assert!(at == 0 || at == 10 * MS);
                at == 0
            })
            .collect()
    };
    // `reorder 100% gap 5`: every 5th sample goes at once.
    let every_5th = immediate(1.0, 5, 1000);
    assert!(
        every_5th
            .iter()
            .enumerate()
            .all(|(i, &now)| now == (i % 5 == 4))
    );
    // `reorder 25%`: a quarter of the samples.
    let n = 100_000;
    let share = immediate(0.25, 0, n).iter().filter(|&&now| now).count() as f64 / n as f64;
    assert!(
        (share - 0.25).abs() < 4.0 * (0.1875 / n as f64).sqrt(),
        "{share}"
    );
    // `reorder 50% gap 3`: at least 2 delayed samples after each selected one.
    let gapped = immediate(0.5, 3, 10_000);
    let positions: Vec<usize> = (0..gapped.len()).filter(|&i| gapped[i]).collect();
    assert!(positions[0] >= 2 && positions.windows(2).all(|w| w[1] - w[0] >= 3));
    assert!(positions.windows(2).any(|w| w[1] - w[0] == 3));
}

#[test]
fn flapping_outage_drops_or_holds_until_the_up_edge() {
    let profile = |mode, rate| LinkProfile {
        rate,
        outage: Some(Outage::Flapping {
            period_s: 1.0,
            down_fraction: 0.25,
            mode,
        }),
        ..LinkProfile::default()
    };
    let spacing = 10 * MS;
    let drop = fates(&profile(OutageMode::Drop, None), 1, 1000, spacing);
    let hold = fates(&profile(OutageMode::Hold, None), 1, 1000, spacing);
    for i in 0..1000 {
        let sent = i * spacing;
        let phase = sent % S;
        let (dropped, held) = (drop[i as usize], release(hold[i as usize]));
        if phase < 250 * MS {
            assert_eq!(dropped, Fate::Drop(DropCause::Outage), "{sent}");
            assert_eq!(held, sent - phase + 250 * MS);
        } else {
            assert_eq!(release(dropped), sent);
            assert_eq!(held, sent);
        }
    }
    // Held samples burst onto the link at the up edge, one after the other.
    let rate = Some(Rate {
        bytes_per_s: 100_000.0,
        queue_bytes: None,
    });
    let burst = fates(&profile(OutageMode::Hold, rate), 1, 25, spacing);
    for (i, fate) in burst.into_iter().enumerate() {
        assert_eq!(release(fate), 250 * MS + (i as u64 + 1) * MS);
    }
}

#[test]
fn down_outage_drops_or_holds_for_the_caller() {
    let profile = |mode| LinkProfile {
        loss: Some(Loss::Bernoulli { p: 0.5 }),
        outage: Some(Outage::Down { mode }),
        ..LinkProfile::default()
    };
    let held = Fate::Deliver {
        at_ns: HOLD_UNTIL_UP,
        duplicate_at_ns: None,
    };
    let lost = Fate::Drop(DropCause::Loss);
    let drop = fates(&profile(OutageMode::Drop), 1, 1000, MS);
    let hold = fates(&profile(OutageMode::Hold), 1, 1000, MS);
    for (dropped, held_or_lost) in drop.into_iter().zip(hold) {
        // Loss comes first, with the same draws in both modes.
        if dropped == lost {
            assert_eq!(held_or_lost, lost);
        } else {
            assert_eq!(dropped, Fate::Drop(DropCause::Outage));
            assert_eq!(held_or_lost, held);
        }
    }
}

#[test]
fn validate_names_every_bad_field() {
    assert_eq!(LinkProfile::default().validate(), vec![]);
    let bad = LinkProfile {
        delay: Some(Delay {
            base_s: -0.1,
            jitter_s: f64::NAN,
            distribution: Distribution::Normal,
            correlation: 1.5,
        }),
        loss: Some(Loss::GilbertElliott {
            p: 0.1,
            r: -0.2,
            loss_bad: 2.0,
            loss_good: 0.0,
        }),
        duplicate: Some(Duplicate { p: 1.01 }),
        reorder: Some(Reorder { p: 0.5, gap: 2 }),
        order: Order::Any,
        rate: Some(Rate {
            bytes_per_s: 0.0,
            queue_bytes: None,
        }),
        outage: Some(Outage::Flapping {
            period_s: f64::INFINITY,
            down_fraction: -0.5,
            mode: OutageMode::Drop,
        }),
    };
    let problems = bad.validate();
    let paths: Vec<&str> = problems.iter().map(|(path, _)| path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "delay.base_s",
            "delay.jitter_s",
            "delay.correlation",
            "loss.r",
            "loss.loss_bad",
            "duplicate.p",
            "rate.bytes_per_s",
            "outage.period_s",
            "outage.down_fraction",
        ]
    );
    assert_eq!(problems[3].1, "must be in [0, 1] (got -0.2)");
    assert_eq!(problems[0].1, "must be in [0, 3600] s (got -0.1)");

    let bernoulli = LinkProfile {
        loss: Some(Loss::Bernoulli { p: 1.2 }),
        reorder: Some(Reorder { p: 0.1, gap: 0 }),
        ..LinkProfile::default()
    };
    let paths: Vec<String> = bernoulli.validate().into_iter().map(|(p, _)| p).collect();
    assert_eq!(paths, ["loss.p", "reorder"]);
}

#[test]
fn profiles_load_from_toml_and_round_trip() {
    let text = r#"
        order = "any"

        [delay]
        base_s = 0.005
        jitter_s = 0.002
        distribution = "paretonormal"
        correlation = 0.25

        [loss]
        model = "gilbert_elliott"
        p = 0.005
        r = 0.5

        [duplicate]
        p = 0.001

        [reorder]
        p = 0.01
        gap = 5

        [rate]
        bytes_per_s = 12500000
        queue_bytes = 200000

        [outage]
        kind = "flapping"
        period_s = 10
        down_fraction = 0.1
        mode = "hold"
    "#;
    let expected = LinkProfile {
        delay: Some(Delay {
            base_s: 0.005,
            jitter_s: 0.002,
            distribution: Distribution::ParetoNormal,
            correlation: 0.25,
        }),
        loss: Some(Loss::GilbertElliott {
            p: 0.005,
            r: 0.5,
            loss_bad: 1.0,
            loss_good: 0.0,
        }),
        duplicate: Some(Duplicate { p: 0.001 }),
        reorder: Some(Reorder { p: 0.01, gap: 5 }),
        order: Order::Any,
        rate: Some(Rate {
            bytes_per_s: 12.5e6,
            queue_bytes: Some(200_000),
        }),
        outage: Some(Outage::Flapping {
            period_s: 10.0,
            down_fraction: 0.1,
            mode: OutageMode::Hold,
        }),
    };
    let profile: LinkProfile = toml::from_str(text).unwrap();
    assert_eq!(profile, expected);
    assert_eq!(profile.validate(), vec![]);
    let written = toml::to_string(&profile).unwrap();
    assert_eq!(toml::from_str::<LinkProfile>(&written).unwrap(), profile);

    let parse = toml::from_str::<LinkProfile>;
    assert_eq!(parse("").unwrap(), LinkProfile::default());
    let minimal = parse(
        "[delay]\nbase_s = 1\n[loss]\nmodel = \"bernoulli\"\np = 0.1\n[outage]\nkind = \"down\"\n",
    );
    let minimal = minimal.unwrap();
    assert_eq!(minimal.delay, delay(1.0, 0.0, Distribution::Uniform));
    assert_eq!(minimal.loss, Some(Loss::Bernoulli { p: 0.1 }));
    assert_eq!(
        minimal.outage,
        Some(Outage::Down {
            mode: OutageMode::Drop
        })
    );
    assert_eq!(minimal.order, Order::Fifo);
    let written = toml::to_string(&minimal).unwrap();
    assert_eq!(toml::from_str::<LinkProfile>(&written).unwrap(), minimal);
    for wrong in [
        "[delay]\nbase_s = 1\njiter_s = 2\n",
        "[delay]\nbase_s = 1\ndistribution = \"lognormal\"\n",
        "[loss]\nmodel = \"bernoulli\"\np = 0.1\nr = 0.2\n",
        "[loss]\nmodel = \"markov\"\np = 0.1\n",
        "[outage]\nkind = \"down\"\nperiod_s = 1\n",
        "corrupt = 0.1\n",
    ] {
        assert!(parse(wrong).is_err(), "accepted {wrong:?}");
    }
}

#[test]
fn link_keys_are_stable_and_separate_their_fields() {
    let key = link_key(7, "fleetlab/drone-1/cmd", "mission-server", "drone-1");
    // Computed independently (Python) from the documented definition.
    assert_eq!(key, 0x5b30_1d20_622d_2fc8);
    assert_ne!(
        key,
        link_key(8, "fleetlab/drone-1/cmd", "mission-server", "drone-1")
    );
    assert_ne!(link_key(7, "a", "b", "c"), link_key(7, "ab", "", "c"));
    assert_ne!(link_key(7, "a", "b", "c"), link_key(7, "a", "c", "b"));
}

//! Tests of the robot taxi: sizes and encoding, walls, pickup and dropoff, the tabular MDP and
//! its solution, the effects and both condition sets, the view and the render.

use super::*;
use help_mdp::{rng_from_seed, value_iteration, Discount, Environment, ObjectView, ValueIterationConfig};
use std::collections::BTreeMap;

fn taxi() -> RobotTaxi {
    RobotTaxi::default()
}

fn state(x: usize, y: usize, heading: usize, passenger: RobotPassenger, destination: usize) -> usize {
    taxi().encode(&RobotState { x, y, heading, passenger, destination }).unwrap()
}

/// The outcomes of a pair as (next state parts, probability).
fn outcomes(t: &RobotTaxi, s: usize, a: RobotAction) -> Vec<(RobotState, f64, f64, bool)> {
    t.outcomes(s, a.index())
        .unwrap()
        .into_iter()
        .map(|o| (t.decode(o.next_state).unwrap(), o.probability, o.reward, o.terminal))
        .collect()
}

#[test]
fn sizes_start_states_and_encoding() {
    let t = taxi();
    assert_eq!(t.n_states(), 6000);
    assert_eq!(t.n_actions(), 6);
    assert_eq!(t.start_states().len(), 25 * 12 * 12);
    for s in 0..N_STATES {
        assert_eq!(t.encode(&t.decode(s).unwrap()).unwrap(), s);
    }
    assert!(t.decode(6000).is_err());
    let ok = RobotState { x: 0, y: 0, heading: 0, passenger: RobotPassenger::AtStand(0), destination: 1 };
    assert!(t.encode(&RobotState { heading: 12, ..ok }).is_err());
    assert!(t.encode(&RobotState { x: 5, ..ok }).is_err());
    assert!(t.encode(&RobotState { passenger: RobotPassenger::AtStand(4), ..ok }).is_err());
    assert!(t.outcomes(0, 6).is_err());
    assert_eq!(t.action_name(2), "turn_left");
    let mut rng = rng_from_seed(4);
    for _ in 0..50 {
        assert!(t.start_states().binary_search(&t.reset(&mut rng)).is_ok());
    }
}

#[test]
fn forward_in_open_space_follows_the_noise_model() {
    let t = taxi();
    // (2,2) heading 30 degrees: dominant direction east; left is north, right is south.
    let s = state(2, 2, 1, RobotPassenger::AtStand(0), 1);
    let mut got: Vec<((usize, usize), f64)> = outcomes(&t, s, RobotAction::Forward)
        .iter()
        .map(|(n, p, r, term)| {
            assert_eq!((*r, *term, n.heading), (-1.0, false, 1));
            ((n.x, n.y), *p)
        })
        .collect();
    got.sort_by_key(|entry| entry.0);
    let expected = [((2, 1), 0.05), ((2, 2), 0.1), ((2, 3), 0.05), ((3, 2), 0.8)];
    assert_eq!(got.len(), expected.len());
    for (g, e) in got.iter().zip(expected) {
        assert_eq!(g.0, e.0);
        assert!((g.1 - e.1).abs() < 1e-12, "{got:?}");
    }
    // Backward at heading 90 (north): behind is south.
    let s = state(2, 2, 3, RobotPassenger::AtStand(0), 1);
    let back: Vec<_> = outcomes(&t, s, RobotAction::Backward).iter().map(|(n, p, _, _)| ((n.x, n.y), *p)).collect();
    assert!(back.contains(&((2, 1), 0.8)));
}

#[test]
fn walls_stop_motion() {
    let t = taxi();
    // Top-right corner G (4,4), heading east: ahead (east) and left (north) are walls.
    let s = state(4, 4, 0, RobotPassenger::AtStand(0), 2);
    assert_eq!(t.terms(s) & WALLS, WALL_IN_FRONT | WALL_TO_LEFT);
    let fwd = outcomes(&t, s, RobotAction::Forward);
    assert_eq!(fwd.len(), 2);
    assert!(fwd.iter().any(|(n, p, _, _)| (n.x, n.y) == (4, 4) && (p - 0.95).abs() < 1e-12));
    assert!(fwd.iter().any(|(n, p, _, _)| (n.x, n.y) == (4, 3) && (p - 0.05).abs() < 1e-12));
    // A turn there never leaves the cell (its creep is blocked), and the heading still turns.
    for (n, _, _, _) in outcomes(&t, s, RobotAction::TurnLeft) {
        assert_eq!((n.x, n.y), (4, 4));
        assert!(n.heading == 2 || n.heading == 3);
    }
    // Every move in every state stays on the table, and a wall term blocks exactly its move.
    for s in 0..N_STATES {
        let parts = t.decode(s).unwrap();
        for a in [RobotAction::Forward, RobotAction::Backward] {
            let way = if a == RobotAction::Forward { WALL_IN_FRONT } else { WALL_BEHIND };
            let stays: f64 =
                outcomes(&t, s, a).iter().filter(|(n, ..)| (n.x, n.y) == (parts.x, parts.y)).map(|o| o.1).sum();
            let expected_min = if t.terms(s) & way != 0 { 0.9 } else { 0.1 };
            assert!(stays >= expected_min - 1e-12, "state {s} {a:?}");
        }
    }
}

#[test]
fn turns_average_75_degrees() {
    let t = taxi();
    let s = state(2, 2, 0, RobotPassenger::AtStand(0), 1);
    for (action, sign) in [(RobotAction::TurnLeft, 1.0), (RobotAction::TurnRight, -1.0)] {
        let mean: f64 = outcomes(&t, s, action)
            .iter()
            .map(|(n, p, _, _)| {
                let bins = (n.heading as i64).rem_euclid(12);
                let bins = if bins > 6 { bins - 12 } else { bins };
                p * bins as f64 * 30.0
            })
            .sum();
        assert!((mean - sign * 75.0).abs() < 1e-9, "{action:?}: {mean}");
        let creep: f64 = outcomes(&t, s, action).iter().filter(|(n, ..)| (n.x, n.y) == (3, 2)).map(|o| o.1).sum();
        assert!((creep - 0.2).abs() < 1e-12);
    }
}

#[test]
fn pickup_works_only_when_the_passenger_is_reachable() {
    let t = taxi();
    let mut n_reachable = 0;
    for s in 0..N_STATES {
        let parts = t.decode(s).unwrap();
        let out = outcomes(&t, s, RobotAction::Pickup);
        assert_eq!(out.len(), 1);
        let (next, p, reward, terminal) = out[0];
        assert_eq!((p, reward, terminal), (1.0, -1.0, false));
        if t.terms(s) & PASSENGER_REACHABLE != 0 {
            n_reachable += 1;
            assert_eq!(next, RobotState { passenger: RobotPassenger::InRobot, ..parts });
        } else {
            assert_eq!(next, parts, "state {s}");
        }
    }
    // Each stand has two neighbours facing it, each with 3 headings: 4 x 2 x 3 poses x 4 destinations.
    assert_eq!(n_reachable, 4 * 2 * 3 * 4);
    // Facing G (4,4) from (3,4) heading east: reachable; from (3,4) heading west: not.
    assert_ne!(t.terms(state(3, 4, 0, RobotPassenger::AtStand(1), 0)) & PASSENGER_REACHABLE, 0);
    assert_eq!(t.terms(state(3, 4, 6, RobotPassenger::AtStand(1), 0)) & PASSENGER_REACHABLE, 0);
    // In the passenger's own cell the gripper's nudge misses it.
    assert_eq!(t.terms(state(4, 4, 0, RobotPassenger::AtStand(1), 0)) & PASSENGER_REACHABLE, 0);
}

#[test]
fn the_correct_dropoff_earns_one_and_ends_the_episode() {
    let t = taxi();
    // At B (4,0) = stand 3 with the passenger aboard, destination B.
    let s = state(4, 0, 5, RobotPassenger::InRobot, 3);
    let out = outcomes(&t, s, RobotAction::Dropoff);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].0.passenger, RobotPassenger::AtStand(3));
    assert_eq!((out[0].1, out[0].2, out[0].3), (1.0, 1.0, true));
    // At another stand, or without the passenger: -1 and nothing happens.
    for s in [state(0, 0, 5, RobotPassenger::InRobot, 3), state(4, 0, 5, RobotPassenger::AtStand(0), 3)] {
        let out = outcomes(&t, s, RobotAction::Dropoff);
        assert_eq!(out, vec![(t.decode(s).unwrap(), 1.0, -1.0, false)]);
    }
    for s in 0..N_STATES {
        for a in RobotAction::ALL {
            for (_, _, reward, terminal) in outcomes(&t, s, a) {
                assert_eq!(terminal, reward == 1.0);
                assert!(!terminal || a == RobotAction::Dropoff);
            }
        }
    }
}

#[test]
fn the_tabular_mdp_is_valid_and_value_iteration_converges() {
    let t = taxi();
    let mdp = t.tabular_mdp();
    assert_eq!(mdp.n_states(), 6000);
    assert!(!mdp.is_deterministic());
    assert_eq!(mdp.start_states().len(), 3600);
    for gamma in [1.0, 0.95] {
        let v = value_iteration(&mdp, &ValueIterationConfig::new(Discount::new(gamma).unwrap())).unwrap();
        for &s in t.start_states() {
            assert!(v.values[s] < 1.0 && v.values[s] > -60.0, "state {s}: {}", v.values[s]);
        }
    }
    // Sampling follows the table.
    let mut rng = rng_from_seed(9);
    let s = state(2, 2, 1, RobotPassenger::AtStand(0), 1);
    let n = 20_000;
    let ahead = (0..n).filter(|_| t.decode(t.step(s, 0, &mut rng).next_state).unwrap().x == 3).count();
    assert!((ahead as f64 / n as f64 - 0.8).abs() < 0.02);
    // Without noise the robot is deterministic.
    assert!(RobotTaxi::new(MotionNoise::none()).unwrap().tabular_mdp().is_deterministic());
}

#[test]
fn bad_noise_is_an_error() {
    for noise in [
        MotionNoise { move_success: 1.2, ..MotionNoise::default() },
        MotionNoise { slip: -0.1, ..MotionNoise::default() },
        MotionNoise { large_turn: f64::NAN, ..MotionNoise::default() },
        MotionNoise { move_success: 0.8, slip: 0.3, ..MotionNoise::default() },
    ] {
        assert!(matches!(RobotTaxi::new(noise), Err(RobotTaxiError::BadNoise { .. })));
    }
}

#[test]
fn every_outcome_is_one_effect_and_effects_round_trip() {
    let t = taxi();
    for index in 0..N_EFFECTS {
        let e = RobotEffect::from_index(index).unwrap();
        assert_eq!(e.index(), Some(index));
    }
    assert_eq!(RobotEffect::from_index(N_EFFECTS), None);
    for s in 0..N_STATES {
        for a in 0..N_ACTIONS {
            for o in t.outcomes(s, a).unwrap() {
                let effect = t.effect_of(s, o.next_state).unwrap_or_else(|| panic!("{s} {a}"));
                assert_eq!(t.apply_effect_with_walls(s, &effect), Some(o.next_state));
                assert_eq!(t.apply_effect(s, &effect), Some(o.next_state));
            }
        }
    }
    // Moving ahead off the table: None when walls are learned, staying when they are given.
    let corner = state(4, 4, 0, RobotPassenger::AtStand(0), 2);
    let ahead = RobotEffect { movement: Movement::Ahead, ..RobotEffect::NONE };
    assert_eq!(t.apply_effect(corner, &ahead), None);
    assert_eq!(t.apply_effect_with_walls(corner, &ahead), Some(corner));
    assert_eq!(t.effect_of(corner, state(0, 0, 0, RobotPassenger::AtStand(0), 2)), None, "no jumps");
}

/// The effect distribution of a pair, keyed by effect index (probabilities rounded for comparison).
fn distribution(t: &RobotTaxi, s: usize, a: usize) -> BTreeMap<usize, i64> {
    t.effect_distribution(s, a)
        .unwrap()
        .into_iter()
        .map(|(e, p)| (e.index().unwrap(), (p * 1e9).round() as i64))
        .collect()
}

#[test]
fn the_settings_have_6_and_54_conditions() {
    assert_eq!(RobotTaxiSetting::WallsGiven.n_conditions(), 6);
    assert_eq!(RobotTaxiSetting::WallsLearned.n_conditions(), 54);
    for setting in RobotTaxiSetting::ALL {
        assert!(setting.conditions(6).is_empty());
        for c in setting.all_conditions() {
            assert_eq!(c.values & !c.mask, 0);
        }
    }
}

/// Within every condition, every state has the same effect distribution: the conditions are
/// enough to learn the dynamics. Outside them the walls-given reading predicts it, or nothing happens.
#[test]
fn the_conditions_suffice_to_describe_the_dynamics() {
    let t = taxi();
    for setting in RobotTaxiSetting::ALL {
        for action in 0..N_ACTIONS {
            let conditions = setting.conditions(action);
            let mut per_condition: Vec<Option<BTreeMap<usize, i64>>> = vec![None; conditions.len()];
            for s in 0..N_STATES {
                let terms = t.terms(s);
                let matching: Vec<usize> = (0..conditions.len()).filter(|&i| conditions[i].matches(terms)).collect();
                assert!(matching.len() <= 1, "{setting:?} action {action} state {s}: overlapping conditions");
                let d = distribution(&t, s, action);
                match matching.first() {
                    Some(&i) => match &per_condition[i] {
                        Some(seen) => assert_eq!(seen, &d, "{setting:?} action {action} condition {i} state {s}"),
                        None => per_condition[i] = Some(d),
                    },
                    None if action >= RobotAction::Pickup.index() => {
                        assert_eq!(d, BTreeMap::from([(RobotEffect::NONE.index().unwrap(), 1_000_000_000)]));
                    }
                    None => {
                        assert_eq!(
                            setting,
                            RobotTaxiSetting::WallsGiven,
                            "walls-learned motion conditions cover every state"
                        );
                    }
                }
            }
            let n_met = per_condition.iter().filter(|d| d.is_some()).count();
            // Walls learned: reachable passengers are seen only with a single side wall (2 of 9
            // configurations), deliveries only in corners (4 of 9).
            let expected = match (setting, action) {
                (RobotTaxiSetting::WallsLearned, 4) => 2,
                (RobotTaxiSetting::WallsLearned, 5) => 4,
                _ => conditions.len(),
            };
            assert_eq!(n_met, expected, "{setting:?} action {action}: conditions some state meets");
        }
    }
    // Walls given: next to a wall, the open-space distribution with blocked movements turned into stays.
    let open = state(2, 2, 1, RobotPassenger::AtStand(0), 1);
    for s in 0..N_STATES {
        for action in 0..4 {
            let mut predicted: BTreeMap<usize, f64> = BTreeMap::new();
            for (e, p) in t.effect_distribution(open, action).unwrap() {
                let next = t.apply_effect_with_walls(s, &e).unwrap();
                let seen = t.effect_of(s, next).unwrap();
                *predicted.entry(seen.index().unwrap()).or_default() += p;
            }
            let predicted: BTreeMap<usize, i64> =
                predicted.into_iter().map(|(k, p)| (k, (p * 1e9).round() as i64)).collect();
            assert_eq!(predicted, distribution(&t, s, action), "state {s} action {action}");
        }
    }
}

#[test]
fn terms_and_attributes() {
    let t = taxi();
    assert_eq!(t.term_names(), TERM_NAMES.map(String::from).to_vec());
    assert_eq!(t.attribute_names().len(), 8);
    // (0,2) heading north: the west wall is to the left.
    let s = state(0, 2, 3, RobotPassenger::AtStand(2), 1);
    assert_eq!(t.terms(s), WALL_TO_LEFT);
    // (0,2) heading 180 (west): the wall is in front.
    assert_eq!(t.terms(state(0, 2, 6, RobotPassenger::AtStand(2), 1)), WALL_IN_FRONT);
    // (0,1) heading 270 (south) facing Y (0,0): wall to the right (west), passenger reachable.
    assert_eq!(t.terms(state(0, 1, 9, RobotPassenger::AtStand(2), 1)), WALL_TO_RIGHT | PASSENGER_REACHABLE);
    // At the destination with the passenger: in the corner R (0,4), heading east.
    assert_eq!(
        t.terms(state(0, 4, 0, RobotPassenger::InRobot, 0)),
        WALL_TO_LEFT | WALL_BEHIND | HAS_PASSENGER | AT_DESTINATION
    );
    for s in 0..N_STATES {
        assert_eq!(t.state_from_attributes(&t.attributes(s)), Some(s));
    }
    assert_eq!(t.attributes(state(1, 3, 4, RobotPassenger::InRobot, 2)), vec![1, 3, 4, 1, 3, 1, 0, 0]);
    assert_eq!(t.state_from_attributes(&[1, 3, 4, 0, 0, 1, 0, 0]), None, "riding passenger elsewhere");
    assert_eq!(t.state_from_attributes(&[1, 3, 12, 0, 0, 0, 0, 0]), None, "heading 12");
    assert_eq!(t.state_from_attributes(&[1, 3, 4, 1, 1, 0, 0, 0]), None, "passenger not on a stand");
    assert_eq!(t.state_from_attributes(&[1, 3, 4]), None);
    assert!(t.attributes(6000).is_empty());
    assert_eq!(t.terms(6000), 0);
}

#[test]
fn labels_and_render() {
    let t = taxi();
    let s = state(2, 3, 2, RobotPassenger::AtStand(0), 3);
    assert_eq!(t.state_label(s).unwrap(), "robot(2,3) heading=60 passenger=R destination=B");
    let expected = "\
+-----------+
| R . . . G |
| . . ^ . . |
| . . . . . |
| . . . . . |
| Y . . . B |
+-----------+
robot (2,3) heading 60 deg, passenger at R, destination B
";
    assert_eq!(t.render(s).unwrap(), expected);
    let s = state(4, 0, 7, RobotPassenger::InRobot, 1);
    assert!(t.render(s).unwrap().contains("| Y . . . < |\n"));
    assert!(t.state_label(s).unwrap().contains("passenger=robot"));
    assert!(t.render(6000).is_err());
}

/// What the MBP condition-effect learner relies on, through the generic [`EffectView`]: under
/// each setting, the effect distribution of a condition (as seen in the states it is learned
/// from) applied in every state of its [`RobotTaxiSetting::scope`] (with walls stopping
/// movements when they are given) is exactly the true dynamics; states outside every scope do
/// nothing. Attribute deltas cannot do this: "ahead" is a different delta per heading.
#[test]
fn scoped_conditions_with_the_effect_view_reproduce_the_dynamics() {
    use help_mdp::EffectView;
    let t = taxi();
    let view: &dyn EffectView = &t;
    assert_eq!(view.n_effects(), N_EFFECTS);
    assert_eq!(view.apply_effect(0, N_EFFECTS), None);
    assert_eq!(view.apply_effect_blocked(N_STATES, 0), None);
    assert_eq!(view.effect_of(N_STATES, 0), None);
    for setting in RobotTaxiSetting::ALL {
        for action in 0..N_ACTIONS {
            let conditions = setting.conditions(action);
            // The distribution of effect indices learned under each condition.
            let mut learned: Vec<Option<BTreeMap<usize, i64>>> = vec![None; conditions.len()];
            for s in 0..N_STATES {
                if let Some(i) = conditions.iter().position(|c| c.matches(t.terms(s))) {
                    let mut d: BTreeMap<usize, i64> = BTreeMap::new();
                    for o in t.outcomes(s, action).unwrap() {
                        *d.entry(view.effect_of(s, o.next_state).unwrap()).or_default() +=
                            (o.probability * 1e9).round() as i64;
                    }
                    learned[i].get_or_insert(d);
                }
            }
            for s in 0..N_STATES {
                let mut truth: BTreeMap<usize, i64> = BTreeMap::new();
                for o in t.outcomes(s, action).unwrap() {
                    *truth.entry(o.next_state).or_default() += (o.probability * 1e9).round() as i64;
                }
                let scope = conditions.iter().position(|c| setting.scope(c).matches(t.terms(s)));
                let predicted: BTreeMap<usize, i64> = match scope.and_then(|i| learned[i].as_ref()) {
                    None => BTreeMap::from([(s, 1_000_000_000)]),
                    Some(d) => {
                        let mut p: BTreeMap<usize, i64> = BTreeMap::new();
                        for (&e, &w) in d {
                            let next = if setting.walls_given() {
                                view.apply_effect_blocked(s, e)
                            } else {
                                view.apply_effect(s, e)
                            };
                            *p.entry(next.unwrap_or(s)).or_default() += w;
                        }
                        p
                    }
                };
                assert_eq!(predicted, truth, "{setting:?} action {action} state {s}");
            }
        }
    }
}

/// With a heading-dependent slip the effect distribution of forward and of the turns differs
/// between an on-axis and an off-axis heading (so one condition per action no longer fits),
/// the veer goes to the side the heading leans to, and nothing changes on the axis.
#[test]
fn heading_slip_makes_the_effects_depend_on_the_heading() {
    let slippy = RobotTaxi::new(MotionNoise { heading_slip: 0.25, ..MotionNoise::default() }).unwrap();
    let plain = taxi();
    let on_axis = state(2, 2, 0, RobotPassenger::AtStand(0), 1);
    let leaning_left = state(2, 2, 1, RobotPassenger::AtStand(0), 1);
    for a in 0..4 {
        assert_eq!(distribution(&slippy, on_axis, a), distribution(&plain, on_axis, a), "action {a} on the axis");
        assert_ne!(
            distribution(&slippy, leaning_left, a),
            distribution(&slippy, on_axis, a),
            "action {a} off the axis"
        );
        let total: f64 = slippy.outcomes(leaning_left, a).unwrap().iter().map(|o| o.probability).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
    // Heading 30 degrees leans north of east: forward veers north (left) with 0.8 * 0.25 more.
    let north: f64 = outcomes(&slippy, leaning_left, RobotAction::Forward)
        .iter()
        .filter(|(n, ..)| (n.x, n.y) == (2, 3))
        .map(|(_, p, ..)| p)
        .sum();
    assert!((north - (0.05 + 0.2)).abs() < 1e-12, "{north}");
    assert!(RobotTaxi::new(MotionNoise { heading_slip: 1.5, ..MotionNoise::default() }).is_err());
}

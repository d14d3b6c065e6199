//! Tests of the taxi dynamics as a whole: sizes and start states, the encoding, every reward
//! case, a spot-check table checked against Gymnasium Taxi-v3's source, and exact planning
//! against the closed-form optimal values. The map, OO view and render have their own tests
//! beside their code.

use super::*;
use help_mdp::{rng_from_seed, value_iteration, Discount, Environment, ValueIterationConfig};
use std::collections::VecDeque;

/// Gymnasium's `encode` for the 5x5 map, written out independently of `Taxi::encode`.
fn gym_encode(row: usize, col: usize, passenger: usize, destination: usize) -> usize {
    ((row * 5 + col) * 5 + passenger) * 4 + destination
}

fn state(taxi: &Taxi, row: usize, col: usize, passenger: Passenger, destination: usize) -> usize {
    taxi.encode(&TaxiState { row, col, passenger, destination }).unwrap()
}

fn step(taxi: &Taxi, s: usize, action: TaxiAction) -> (usize, f64, bool) {
    let t = taxi.step(s, action.index(), &mut rng_from_seed(0));
    (t.next_state, t.reward, t.terminal)
}

#[test]
fn classic_taxi_has_500_states_and_300_start_states() {
    let taxi = Taxi::classic();
    assert_eq!(taxi.n_states(), 500);
    assert_eq!(taxi.n_actions(), 6);
    assert_eq!(taxi.start_states().len(), 300);
    for &s in taxi.start_states() {
        let parts = taxi.decode(s).unwrap();
        assert!(matches!(parts.passenger, Passenger::AtStand(p) if p != parts.destination), "{parts:?}");
    }
    // Exactly the states Gymnasium's initial_state_distrib gives weight: pass_idx < 4 and != dest_idx.
    let expected: Vec<usize> = (0..500).filter(|s| (s / 4) % 5 < 4 && (s / 4) % 5 != s % 4).collect();
    assert_eq!(taxi.start_states(), expected.as_slice());
}

#[test]
fn encoding_is_gymnasiums_and_round_trips() {
    let taxi = Taxi::classic();
    for row in 0..5 {
        for col in 0..5 {
            for passenger in 0..5 {
                for destination in 0..4 {
                    let p = if passenger == 4 { Passenger::InTaxi } else { Passenger::AtStand(passenger) };
                    let parts = TaxiState { row, col, passenger: p, destination };
                    let s = taxi.encode(&parts).unwrap();
                    assert_eq!(s, gym_encode(row, col, passenger, destination));
                    assert_eq!(taxi.decode(s).unwrap(), parts);
                }
            }
        }
    }
    let large = Taxi::large();
    for s in 0..large.n_states() {
        assert_eq!(large.encode(&large.decode(s).unwrap()).unwrap(), s);
    }
}

#[test]
fn out_of_range_parts_and_indices_are_errors() {
    let taxi = Taxi::classic();
    let ok = TaxiState { row: 0, col: 0, passenger: Passenger::AtStand(0), destination: 1 };
    let err = |parts: TaxiState| taxi.encode(&parts).unwrap_err();
    assert_eq!(err(TaxiState { row: 5, ..ok }), TaxiError::FieldOutOfRange { what: "row", value: 5, limit: 5 });
    assert_eq!(err(TaxiState { col: 9, ..ok }), TaxiError::FieldOutOfRange { what: "col", value: 9, limit: 5 });
    assert_eq!(
        err(TaxiState { destination: 4, ..ok }),
        TaxiError::FieldOutOfRange { what: "destination", value: 4, limit: 4 }
    );
    assert_eq!(
        err(TaxiState { passenger: Passenger::AtStand(4), ..ok }),
        TaxiError::FieldOutOfRange { what: "passenger stand", value: 4, limit: 4 }
    );
    assert_eq!(taxi.decode(500).unwrap_err(), TaxiError::StateOutOfRange { state: 500, n_states: 500 });
    assert!(taxi.outcome(500, 0).is_err());
    assert!(taxi.outcome(0, 6).is_err());
    assert!(taxi.check(0, 6).is_err());
}

#[test]
fn actions_are_numbered_and_named_as_in_gymnasium() {
    let taxi = Taxi::classic();
    let names: Vec<String> = (0..6).map(|a| taxi.action_name(a)).collect();
    assert_eq!(names, ["south", "north", "east", "west", "pickup", "dropoff"]);
    for (i, a) in TaxiAction::ALL.iter().enumerate() {
        assert_eq!(a.index(), i);
        assert_eq!(TaxiAction::from_index(i), Some(*a));
    }
    assert_eq!(TaxiAction::from_index(6), None);
    assert_eq!(taxi.action_name(7), "a7");
}

/// Moves: -1 each; north/south stop only at the border, east/west at every wall, in every state.
#[test]
fn moves_cost_one_and_stop_exactly_at_walls_and_border() {
    for taxi in [Taxi::classic(), Taxi::large()] {
        let map = taxi.map().clone();
        for s in 0..taxi.n_states() {
            let parts = taxi.decode(s).unwrap();
            let (row, col) = (parts.row, parts.col);
            let cases = [
                (TaxiAction::South, row + 1 < map.n_rows(), (row + 1, col)),
                (TaxiAction::North, row > 0, (row.wrapping_sub(1), col)),
                (TaxiAction::East, !map.blocks_east(row, col), (row, col + 1)),
                (TaxiAction::West, !map.blocks_west(row, col), (row, col.wrapping_sub(1))),
            ];
            for (action, open, (to_row, to_col)) in cases {
                let expected = if open { state(&taxi, to_row, to_col, parts.passenger, parts.destination) } else { s };
                assert_eq!(step(&taxi, s, action), (expected, -1.0, false), "{parts:?} {action:?}");
            }
        }
    }
}

/// Pickup: -1 and the passenger in the taxi exactly when it waits on the taxi's cell; else -10, no change.
#[test]
fn pickup_rewards() {
    for taxi in [Taxi::classic(), Taxi::large()] {
        for s in 0..taxi.n_states() {
            let parts = taxi.decode(s).unwrap();
            let here = taxi.map().stand_at(parts.row, parts.col);
            let legal = matches!(parts.passenger, Passenger::AtStand(p) if here == Some(p));
            let expected = if legal {
                (taxi.encode(&TaxiState { passenger: Passenger::InTaxi, ..parts }).unwrap(), -1.0, false)
            } else {
                (s, -10.0, false)
            };
            assert_eq!(step(&taxi, s, TaxiAction::Pickup), expected, "{parts:?}");
        }
    }
}

/// Dropoff: +20 and terminal at the destination with the passenger aboard (passenger index becomes
/// the destination); -1 leaving the passenger at another stand; -10 and no change otherwise.
#[test]
fn dropoff_rewards() {
    for taxi in [Taxi::classic(), Taxi::large()] {
        for s in 0..taxi.n_states() {
            let parts = taxi.decode(s).unwrap();
            let here = taxi.map().stand_at(parts.row, parts.col);
            let left_at = |stand| taxi.encode(&TaxiState { passenger: Passenger::AtStand(stand), ..parts }).unwrap();
            let expected = match (parts.passenger, here) {
                (Passenger::InTaxi, Some(stand)) if stand == parts.destination => {
                    (left_at(stand), DELIVERY_REWARD, true)
                }
                (Passenger::InTaxi, Some(stand)) => (left_at(stand), STEP_REWARD, false),
                _ => (s, ILLEGAL_REWARD, false),
            };
            assert_eq!(step(&taxi, s, TaxiAction::Dropoff), expected, "{parts:?}");
        }
    }
}

/// Gymnasium's (row, col, passenger, destination), passenger 4 meaning in the taxi.
type GymState = (usize, usize, usize, usize);

/// Hand-checked against Gymnasium Taxi-v3's `_build_dry_transitions`, `_pickup` and `_dropoff`:
/// (row, col, passenger, destination) in Gymnasium's numbering, action, then the expected
/// (next state, reward, terminated) with states written as Gymnasium's encoded integers.
#[test]
fn spot_checks_against_gymnasium() {
    use TaxiAction::*;
    let taxi = Taxi::classic();
    #[rustfmt::skip]
    let table: [(GymState, TaxiAction, usize, f64, bool); 18] = [
        ((2, 2, 0, 3), South, 343, -1.0, false),   // open move: (3,2,R,B)
        ((0, 1, 0, 1), East, 21, -1.0, false),     // `|` east of (0,1)
        ((0, 1, 0, 1), West, 1, -1.0, false),      // open: (0,0)
        ((0, 0, 0, 1), North, 1, -1.0, false),     // top border
        ((4, 4, 1, 2), South, 486, -1.0, false),   // bottom border
        ((3, 1, 2, 0), West, 328, -1.0, false),    // `|` west of (3,1)
        ((1, 1, 0, 1), East, 121, -1.0, false),    // `|` east of (1,1)
        ((1, 2, 0, 1), East, 161, -1.0, false),    // open: (1,3)
        ((0, 0, 0, 1), Pickup, 17, -1.0, false),   // legal pickup at R
        ((0, 1, 0, 1), Pickup, 21, -10.0, false),  // no passenger here
        ((0, 0, 4, 1), Pickup, 17, -10.0, false),  // already aboard
        ((4, 3, 3, 3), Pickup, 479, -1.0, false),  // the delivered passenger can be picked up again
        ((4, 3, 4, 3), Dropoff, 475, 20.0, true),  // delivery at B: passenger index = destination
        ((0, 0, 4, 0), Dropoff, 0, 20.0, true),    // delivery at R
        ((4, 0, 4, 3), Dropoff, 411, -1.0, false), // left at Y, not the destination
        ((2, 2, 4, 3), Dropoff, 259, -10.0, false),// not at a stand
        ((4, 3, 0, 3), Dropoff, 463, -10.0, false),// at the destination but the passenger is at R
        ((1, 3, 4, 2), North, 78, -1.0, false),    // the passenger rides along: (0,3,taxi,Y)
    ];
    for ((row, col, passenger, destination), action, next, reward, terminal) in table {
        let s = gym_encode(row, col, passenger, destination);
        assert_eq!(
            step(&taxi, s, action),
            (next, reward, terminal),
            "({row},{col},{passenger},{destination}) {action:?}"
        );
    }
}

#[test]
fn tabular_mdp_is_the_step_table_with_a_uniform_start() {
    for taxi in [Taxi::classic(), Taxi::large()] {
        let mdp = taxi.tabular_mdp();
        assert_eq!((mdp.n_states(), mdp.n_actions()), (taxi.n_states(), 6));
        assert!(mdp.is_deterministic());
        assert_eq!(mdp.start_states(), taxi.start_states());
        let p = 1.0 / taxi.start_states().len() as f64;
        assert!(mdp.start_distribution().iter().all(|&(_, q)| (q - p).abs() < 1e-15));
        let mut rng = rng_from_seed(3);
        for s in 0..taxi.n_states() {
            for a in 0..6 {
                let t = taxi.step(s, a, &mut rng);
                let o = mdp.outcomes(s, a)[0];
                assert_eq!((o.next_state, o.reward, o.terminal), (t.next_state, t.reward, t.terminal));
                assert_eq!(taxi.outcome(s, a).unwrap(), o);
            }
        }
    }
}

#[test]
fn resets_are_uniform_over_the_start_states() {
    let taxi = Taxi::classic();
    let mut rng = rng_from_seed(11);
    let mut counts = vec![0usize; taxi.n_states()];
    let n = 300 * 200;
    for _ in 0..n {
        counts[taxi.reset(&mut rng)] += 1;
    }
    for s in 0..taxi.n_states() {
        if taxi.start_states().contains(&s) {
            // 200 expected; a binomial standard deviation is about 14.
            assert!((120..=280).contains(&counts[s]), "state {s} drawn {} times", counts[s]);
        } else {
            assert_eq!(counts[s], 0, "state {s} is not a start state");
        }
    }
}

/// The fewest steps to the end of the episode from every state, by breadth-first search backwards
/// from the delivering transitions over the deterministic dynamics (no value iteration involved).
fn steps_to_goal(taxi: &Taxi) -> Vec<Option<usize>> {
    let n = taxi.n_states();
    let mut predecessors = vec![Vec::new(); n];
    let mut steps = vec![None; n];
    let mut queue = VecDeque::new();
    for s in 0..n {
        for a in 0..6 {
            let o = taxi.outcome(s, a).unwrap();
            if o.terminal {
                if steps[s].is_none() {
                    steps[s] = Some(1);
                    queue.push_back(s);
                }
            } else {
                predecessors[o.next_state].push(s);
            }
        }
    }
    while let Some(s) = queue.pop_front() {
        let d = steps[s].unwrap();
        for &p in &predecessors[s] {
            if steps[p].is_none() {
                steps[p] = Some(d + 1);
                queue.push_back(p);
            }
        }
    }
    steps
}

/// V*(s) = 20 g^(n-1) - (1 - g^(n-1)) / (1 - g) for a state whose shortest solution takes n steps
/// (n - 1 steps at -1, then +20); with g = 1 the limit 20 - (n - 1).
fn closed_form(n: usize, gamma: f64) -> f64 {
    let k = (n - 1) as f64;
    if gamma == 1.0 {
        20.0 - k
    } else {
        20.0 * gamma.powf(k) - (1.0 - gamma.powf(k)) / (1.0 - gamma)
    }
}

fn check_values_against_closed_form(taxi: &Taxi, states: &[usize], gamma: f64) {
    let mdp = taxi.tabular_mdp();
    let values = value_iteration(&mdp, &ValueIterationConfig::new(Discount::new(gamma).unwrap())).unwrap().values;
    let steps = steps_to_goal(taxi);
    for &s in states {
        let n = steps[s].expect("every taxi state can reach the goal");
        let expected = closed_form(n, gamma);
        assert!((values[s] - expected).abs() < 1e-7, "state {s} ({n} steps): V* = {} but {expected}", values[s]);
    }
}

#[test]
fn optimal_values_match_the_closed_form_on_all_300_start_states() {
    let taxi = Taxi::classic();
    check_values_against_closed_form(&taxi, taxi.start_states(), 0.9);
    check_values_against_closed_form(&taxi, taxi.start_states(), 1.0);
    // By hand: the quickest start states are the taxi on R or Y with the passenger there and the
    // other one the destination: pickup, four moves along column 0, dropoff.
    let steps = steps_to_goal(&taxi);
    let quickest = taxi.start_states().iter().map(|&s| steps[s].unwrap()).min();
    assert_eq!(quickest, Some(6));
    assert_eq!(steps[state(&taxi, 4, 0, Passenger::AtStand(2), 0)], Some(6));
}

#[test]
fn value_iteration_solves_the_large_taxi() {
    let taxi = Taxi::large();
    assert_eq!(taxi.n_states(), 100 * 9 * 8);
    assert_eq!(taxi.start_states().len(), 100 * 8 * 7);
    check_values_against_closed_form(&taxi, taxi.start_states(), 0.95);
    check_values_against_closed_form(&taxi, taxi.start_states(), 1.0);
}

/// A worked example of one optimal episode: from (3,1) with the passenger at R bound for B, the
/// greedy policy of V* delivers in the BFS number of steps and collects the closed-form return.
#[test]
fn the_greedy_policy_delivers_in_the_fewest_steps() {
    let taxi = Taxi::classic();
    let mdp = taxi.tabular_mdp();
    let gamma = Discount::new(0.9).unwrap();
    let values = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap().values;
    let policy = help_mdp::greedy_policy(&mdp, &values, gamma).unwrap();
    let start = state(&taxi, 3, 1, Passenger::AtStand(0), 3);
    let mut s = start;
    let mut rng = rng_from_seed(0);
    let mut episode = help_mdp::Episode::new(start);
    while !episode.ended() && episode.len() < 100 {
        let t = taxi.step(s, policy.action(s), &mut rng);
        episode.transitions.push(t);
        s = t.next_state;
    }
    let n = steps_to_goal(&taxi)[start].unwrap();
    assert_eq!(episode.len(), n);
    assert!((episode.discounted_return(0.9) - closed_form(n, 0.9)).abs() < 1e-9);
    assert_eq!(taxi.state_label(s).unwrap(), "taxi(4,3) passenger=B destination=B");
}

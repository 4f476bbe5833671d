//! The methods on synthetic objectives with a known optimum, driven by
//! their ask/tell interface: each reaches the optimum within a stated
//! budget, never spends more than its budget, and is deterministic.

use super::*;
use serde_json::json;

/// A replicate's "draw": a fixed noise level per replicate (common random
/// numbers: every candidate sees the same one on replicate r).
fn noise(r: u32) -> f64 {
    // A fixed, irregular sequence in [−1, 1].
    ((f64::from(r) * 0.618_033_988_75).fract() - 0.5) * 2.0
}

fn continuous(lo: f64, hi: f64, log: bool, path: &str) -> Param {
    Param {
        path: path.into(),
        kind: ParamKind::Continuous {
            log,
            lo: vec![lo],
            hi: vec![hi],
            shape: Shape::Scalar,
        },
    }
}

fn settings(method: Method, budget: u64, replicates: u32, seed: u64) -> Settings {
    Settings {
        method,
        direction: Direction::LowerIsBetter,
        replicates,
        budget,
        seed,
        block: 2,
        first_test: 5,
        population: None,
        alpha: 0.05,
    }
}

/// Drive `search` to its end with `objective(point values, replicate)`;
/// checks that no request repeats an evaluation already told.
fn drive(
    space: &Space,
    search: &mut dyn Search,
    objective: &dyn Fn(&[DimensionValue], u32) -> Outcome,
) {
    loop {
        let requests = search.ask();
        if requests.is_empty() {
            return;
        }
        let outcomes: Vec<(Request, Outcome)> = requests
            .iter()
            .map(|q| {
                let c = &search.candidates()[q.candidate];
                assert!(!c.results.contains_key(&q.replicate), "asked twice: {q:?}");
                let values = space.dimension_values(&c.point);
                (*q, objective(&values, q.replicate))
            })
            .collect();
        search.tell(&outcomes);
    }
}

fn number(v: &DimensionValue) -> f64 {
    match v {
        DimensionValue::Number(x) => *x,
        DimensionValue::Choice(c) => c.as_f64().unwrap(),
    }
}

/// Two continuous keys, optimum at (0.3, 70) with a log axis on the second.
fn two_dims() -> Space {
    Space {
        params: vec![
            continuous(0.0, 1.0, false, "a"),
            continuous(1.0, 1000.0, true, "b"),
        ],
    }
}

fn bowl(values: &[DimensionValue], r: u32) -> Outcome {
    let a = number(&values[0]);
    let b = number(&values[1]).log10();
    let f = (a - 0.3).powi(2) + (b - 70f64.log10()).powi(2) + 1.0 + 0.02 * noise(r);
    Outcome::Value(f)
}

fn winner(space: &Space, search: &dyn Search) -> Vec<f64> {
    let best = search.best().expect("a winner");
    space
        .dimension_values(&search.candidates()[best].point)
        .iter()
        .map(number)
        .collect()
}

#[test]
fn race_reaches_the_optimum_of_a_noisy_bowl_within_its_budget() {
    let space = two_dims();
    let s = settings(Method::Race, 3000, 16, 7);
    let mut search = start(&space, &s).unwrap();
    drive(&space, search.as_mut(), &bowl);
    assert!(search.spent() <= 3000);
    let w = winner(&space, search.as_ref());
    assert!((w[0] - 0.3).abs() < 0.05, "{w:?}");
    assert!((w[1].log10() - 70f64.log10()).abs() < 0.1, "{w:?}");
    // Racing eliminated candidates, and at least two iterations ran.
    assert!(search.candidates().iter().any(|c| c.eliminated.is_some()));
    assert!(search.iteration() >= 2);
}

#[test]
fn race_eliminates_a_clearly_worse_choice_and_keeps_the_best() {
    // One choice key: value 1 is best by 1.0 on every replicate, and one
    // continuous key that does not matter.
    let space = Space {
        params: vec![
            Param {
                path: "k".into(),
                kind: ParamKind::Choice(vec![json!(1), json!(2), json!(3)]),
            },
            continuous(0.0, 1.0, false, "x"),
        ],
    };
    let objective = |v: &[DimensionValue], r: u32| {
        let k = match &v[0] {
            DimensionValue::Choice(c) => c.as_f64().unwrap(),
            DimensionValue::Number(_) => unreachable!(),
        };
        Outcome::Value(k + 0.1 * noise(r) + 0.001 * number(&v[1]))
    };
    let s = settings(Method::Race, 2000, 20, 3);
    let mut search = start(&space, &s).unwrap();
    drive(&space, search.as_mut(), &objective);
    let best = &search.candidates()[search.best().unwrap()];
    assert_eq!(best.point.choices, vec![0]);
    // Every eliminated candidate is worse than the winner on the
    // replicates it was raced on.
    let eliminated: Vec<&Candidate> = search
        .candidates()
        .iter()
        .filter(|c| c.eliminated.is_some())
        .collect();
    assert!(!eliminated.is_empty());
    let mean_on = |c: &Candidate, k: u32| -> f64 {
        let v: Vec<f64> = (0..k).map(|r| c.results[&r].value().unwrap()).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    for c in &eliminated {
        let e = c.eliminated.unwrap();
        assert!(e.after_replicates >= 5, "{e:?}");
        assert!(mean_on(c, e.after_replicates) > mean_on(best, e.after_replicates));
    }
    // The worse choices were eliminated, each of them at some point.
    assert!(eliminated.iter().any(|c| c.point.choices == vec![2]));
}

#[test]
fn cmaes_reaches_the_optimum_of_the_bowl() {
    let space = two_dims();
    let s = settings(Method::CmaEs, 16 * 8 * 40, 8, 11);
    let mut search = start(&space, &s).unwrap();
    drive(&space, search.as_mut(), &bowl);
    assert!(search.spent() <= 16 * 8 * 40);
    let w = winner(&space, search.as_ref());
    assert!((w[0] - 0.3).abs() < 0.01, "{w:?}");
    assert!((w[1].log10() - 70f64.log10()).abs() < 0.01, "{w:?}");
}

#[test]
fn a_cmaes_generation_is_lambda_candidates_on_every_replicate() {
    let space = two_dims();
    let s = settings(Method::CmaEs, 16 * 4 * 3, 4, 1);
    let mut search = start(&space, &s).unwrap();
    let first = search.ask();
    assert_eq!(first.len(), 16 * 4);
    let mut per_candidate = std::collections::BTreeMap::<usize, Vec<u32>>::new();
    for q in &first {
        per_candidate
            .entry(q.candidate)
            .or_default()
            .push(q.replicate);
    }
    assert_eq!(per_candidate.len(), 16);
    assert!(per_candidate.values().all(|r| r == &[0, 1, 2, 3]));
}

#[test]
fn random_search_spends_its_budget_on_whole_candidates() {
    let space = two_dims();
    let s = settings(Method::Random, 8 * 100 + 5, 8, 2);
    let mut search = start(&space, &s).unwrap();
    drive(&space, search.as_mut(), &bowl);
    assert_eq!(search.spent(), 800);
    assert_eq!(search.candidates().len(), 100);
    let w = winner(&space, search.as_ref());
    // 100 Sobol points in 2-D: the best is within a cell of ~0.1 of the optimum.
    assert!((w[0] - 0.3).abs() < 0.1, "{w:?}");
}

#[test]
fn no_method_spends_more_than_its_budget_and_each_is_deterministic() {
    let space = two_dims();
    for method in Method::ALL {
        for budget in [150u64, 333, 1000] {
            let s = settings(method, budget, 6, 5);
            let Ok(mut a) = start(&space, &s) else {
                // Too small for one step of the method: refused, not overspent.
                assert!(budget < smallest_step(&space, &s).1);
                continue;
            };
            drive(&space, a.as_mut(), &bowl);
            assert!(a.spent() <= budget, "{method:?} {budget}: {}", a.spent());
            let mut b = start(&space, &s).unwrap();
            drive(&space, b.as_mut(), &bowl);
            assert_eq!(a.candidates(), b.candidates(), "{method:?}");
            assert_eq!(a.best(), b.best());
            let other = settings(method, budget, 6, 6);
            let mut c = start(&space, &other).unwrap();
            drive(&space, c.as_mut(), &bowl);
            assert_ne!(
                a.candidates()[0].point,
                c.candidates()[0].point,
                "{method:?}"
            );
        }
    }
}

#[test]
fn a_region_that_diverges_never_wins() {
    // The optimum of the smooth part (a = 0.3) lies inside a band that
    // diverges on half of the replicates; the winner must avoid it.
    let space = two_dims();
    let objective = |v: &[DimensionValue], r: u32| {
        let a = number(&v[0]);
        if (0.2..0.4).contains(&a) && r.is_multiple_of(2) {
            Outcome::Diverged
        } else {
            bowl(v, r)
        }
    };
    for method in Method::ALL {
        let s = settings(method, 2000, 10, 4);
        let mut search = start(&space, &s).unwrap();
        drive(&space, search.as_mut(), &objective);
        let best = &search.candidates()[search.best().unwrap()];
        assert_eq!(best.score().n_not_ok(), 0, "{method:?}");
        let w = winner(&space, search.as_ref());
        assert!(!(0.2..0.4).contains(&w[0]), "{method:?} {w:?}");
    }
}

#[test]
fn budgets_below_one_step_are_refused_with_the_step_named() {
    let space = two_dims();
    let e = start(&space, &settings(Method::Race, 9, 8, 1))
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "a budget of 9 runs is smaller than one race to the first test: 2 candidates × 5 \
         replicates (10 runs); raise `search.budget` to at least 10"
    );
    let e = start(&space, &settings(Method::CmaEs, 100, 8, 1))
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("CMA-ES generation of 16 candidates × 8 replicates (128 runs)")
    );
    assert!(
        start(
            &Space { params: vec![] },
            &settings(Method::Race, 100, 8, 1)
        )
        .is_err()
    );
}

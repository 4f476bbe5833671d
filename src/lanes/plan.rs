//! Which runs go into which lane batch: runs of one [`LaneShape`] are
//! grouped, sorted by their number of steps (so that a batch's lanes end
//! together and few lanes idle), and cut into batches of [`LANES`]; runs
//! without a shape, or that the caller keeps scalar, stay single.

use super::{LANES, LaneShape};
use crate::config::RunConfig;

/// One unit of work for a worker: indices into the caller's list of runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WorkItem {
    /// One run on the scalar path.
    Scalar(usize),
    /// Up to [`LANES`] runs of one shape, advanced together.
    Lanes(Vec<usize>),
}

impl WorkItem {
    /// The runs of the item (indices into the configurations it was made from).
    pub fn runs(&self) -> &[usize] {
        match self {
            WorkItem::Scalar(i) => std::slice::from_ref(i),
            WorkItem::Lanes(v) => v,
        }
    }
}

/// Split runs into work items. `lanes_allowed(i)` is false for a run that
/// must stay scalar (e.g. one that records its trajectory). Items come in a
/// deterministic order: lane batches by first appearance of their shape,
/// then scalar runs in their order. A shape with a single run stays scalar
/// (a lane batch of one gains nothing).
pub fn work_items<'a>(
    configs: impl IntoIterator<Item = &'a RunConfig>,
    lanes_allowed: impl Fn(usize) -> bool,
) -> Vec<WorkItem> {
    let mut shapes: Vec<(LaneShape, Vec<(usize, usize)>)> = Vec::new();
    let mut scalar = Vec::new();
    for (i, config) in configs.into_iter().enumerate() {
        let shape = if lanes_allowed(i) {
            LaneShape::of(config)
        } else {
            None
        };
        match shape {
            None => scalar.push(i),
            Some(s) => {
                let steps = config.sim.steps();
                match shapes.iter_mut().find(|(t, _)| *t == s) {
                    Some((_, v)) => v.push((steps, i)),
                    None => shapes.push((s, vec![(steps, i)])),
                }
            }
        }
    }
    let mut items = Vec::new();
    for (_, mut runs) in shapes {
        if runs.len() == 1 {
            scalar.push(runs[0].1);
            continue;
        }
        // Stable: equal durations keep the plan's order.
        runs.sort_by_key(|&(steps, _)| std::cmp::Reverse(steps));
        for chunk in runs.chunks(LANES) {
            items.push(WorkItem::Lanes(chunk.iter().map(|&(_, i)| i).collect()));
        }
    }
    scalar.sort_unstable();
    items.extend(scalar.into_iter().map(WorkItem::Scalar));
    items
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(yaml: &str) -> RunConfig {
        RunConfig::from_yaml_str(yaml, "test").unwrap().into_inner()
    }

    #[test]
    fn groups_by_shape_sorts_by_duration_and_keeps_the_rest_scalar() {
        let fuzzy = config("controller: {pd: {}, fuzzy: {}}");
        let pd = config("controller: {pd: {}}");
        let learning = config("controller: {pd: {}, fuzzy: {eta_center: 1.0}}");
        // LANES + 2 fuzzy runs, alternately 10 s and 20 s.
        let n = LANES + 2;
        let mut configs = Vec::new();
        for i in 0..n {
            let mut c = fuzzy.clone();
            c.sim.duration = if i % 2 == 0 { 10.0 } else { 20.0 };
            configs.push(c);
        }
        configs.push(pd.clone()); // n
        configs.push(learning); // n + 1
        configs.push(pd); // n + 2
        configs.push(fuzzy.clone()); // n + 3: recorded, stays scalar
        let items = work_items(&configs, |i| i != n + 3);
        // The 20 s runs first, then the 10 s ones, plan order within each.
        let mut by_duration: Vec<usize> = (1..n).step_by(2).collect();
        by_duration.extend((0..n).step_by(2));
        assert_eq!(
            items,
            vec![
                WorkItem::Lanes(by_duration[..LANES].to_vec()),
                WorkItem::Lanes(by_duration[LANES..].to_vec()),
                WorkItem::Lanes(vec![n, n + 2]),
                WorkItem::Scalar(n + 1),
                WorkItem::Scalar(n + 3),
            ]
        );
        // A lone run of a shape stays scalar.
        assert_eq!(
            work_items(&configs[..1], |_| true),
            vec![WorkItem::Scalar(0)]
        );
    }
}

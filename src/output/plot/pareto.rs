//! The non-dominated front of a trade-off between two costs where lower
//! is better on both (e.g. control effort and a tracking error).

/// The indices of the points (x, y) that no other point dominates, in
/// ascending x (ties by y): a point is dominated when another is no worse
/// on both costs and better on one (lower is better). Points with a
/// non-finite cost are left out (neither on the front nor dominating);
/// equal points are both on the front.
pub(crate) fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let finite = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
    let dominates =
        |a: (f64, f64), b: (f64, f64)| a.0 <= b.0 && a.1 <= b.1 && (a.0 < b.0 || a.1 < b.1);
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| finite(&points[i]))
        .filter(|&i| {
            !points
                .iter()
                .filter(|p| finite(p))
                .any(|&p| dominates(p, points[i]))
        })
        .collect();
    front.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_is_the_points_no_other_beats_on_both() {
        // (effort, error):
        // 0 (1, 5)   front: least effort
        // 1 (2, 3)   front
        // 2 (3, 4)   dominated by 1 (2 ≤ 3, 3 < 4)
        // 3 (4, 1)   front: least error
        // 4 (5, 1)   dominated by 3 (same error, more effort)
        // 5 (2, 3)   equal to 1: front too
        // 6 (NaN, 0) left out, dominates nothing
        let points = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 1.0),
            (5.0, 1.0),
            (2.0, 3.0),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&points), vec![0, 1, 5, 3]);
        // One point is its own front; none gives none.
        assert_eq!(pareto_front(&[(1.0, 1.0)]), vec![0]);
        assert!(pareto_front(&[]).is_empty());
        // One point better on both: the front is that point alone.
        assert_eq!(pareto_front(&[(3.0, 3.0), (1.0, 1.0), (2.0, 5.0)]), vec![1]);
    }
}

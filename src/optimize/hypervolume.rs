//! Exact hypervolume of a set of 3-objective points (minimisation) against a reference point:
//! the volume of the union of the boxes `[p, r]`. Points not strictly better than `r` in every
//! objective contribute nothing.
//!
//! Method: sweep the third objective upwards; between two consecutive distinct values the
//! cross-section is the 2-D hypervolume of the points seen so far (a sweep on the first
//! objective). O(n² log n), ample for archives of hundreds of points.

/// The hypervolume of `points` against `reference`.
pub fn hypervolume(points: &[[f64; 3]], reference: [f64; 3]) -> f64 {
    let mut pts: Vec<[f64; 3]> = points
        .iter()
        .copied()
        .filter(|p| (0..3).all(|k| p[k] < reference[k]))
        .collect();
    if pts.is_empty() {
        return 0.0;
    }
    pts.sort_by(|a, b| a[2].total_cmp(&b[2]));
    let mut volume = 0.0;
    let mut slice: Vec<[f64; 2]> = Vec::with_capacity(pts.len());
    let mut k = 0;
    while k < pts.len() {
        let z = pts[k][2];
        while k < pts.len() && pts[k][2] == z {
            slice.push([pts[k][0], pts[k][1]]);
            k += 1;
        }
        let next_z = if k < pts.len() {
            pts[k][2]
        } else {
            reference[2]
        };
        volume += area(&mut slice, [reference[0], reference[1]]) * (next_z - z);
    }
    volume
}

/// The 2-D hypervolume of `points` against `reference` (sorts `points`).
fn area(points: &mut [[f64; 2]], reference: [f64; 2]) -> f64 {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut total = 0.0;
    let mut best_y = reference[1];
    for p in points.iter() {
        if p[1] < best_y {
            // The horizontal strip between p[1] and the lowest y so far is covered from p[0]
            // to the reference (no point further left reaches below best_y).
            total += (reference[0] - p[0]) * (best_y - p[1]);
            best_y = p[1];
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_box() {
        let v = hypervolume(&[[1.0, 2.0, 3.0]], [2.0, 4.0, 7.0]);
        assert!((v - 8.0).abs() < 1e-12);
    }

    #[test]
    fn outside_points_do_not_count() {
        assert_eq!(hypervolume(&[[3.0, 0.0, 0.0]], [2.0, 4.0, 7.0]), 0.0);
        assert_eq!(hypervolume(&[], [2.0, 4.0, 7.0]), 0.0);
    }
}

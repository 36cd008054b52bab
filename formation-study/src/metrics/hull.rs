//! Plane geometry of the hull metrics: the convex hull of the UAVs' XY positions and a
//! point's signed distance to its boundary. Pure functions of points, no run state.

/// (b − a) × (q − a): positive when q is left of a→b.
#[inline]
fn cross(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])
}

#[inline]
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Distance from q to the segment a–b.
fn seg_dist(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    if len2 == 0.0 {
        return dist(a, q);
    }
    let s = (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0);
    dist([a[0] + s * d[0], a[1] + s * d[1]], q)
}

/// Convex hull of `pts` (reordered in place) into `hull`, counter-clockwise, without
/// duplicate or collinear vertices (Andrew's monotone chain). One distinct point gives one
/// vertex, collinear points give the two extreme ones. Allocation-free when `hull` has a
/// capacity of at least `2·pts.len() + 2`.
pub(crate) fn convex_hull_into(pts: &mut [[f64; 2]], hull: &mut Vec<[f64; 2]>) {
    hull.clear();
    pts.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut m = 0;
    for i in 0..pts.len() {
        if m == 0 || pts[i] != pts[m - 1] {
            pts[m] = pts[i];
            m += 1;
        }
    }
    let pts = &pts[..m];
    if m <= 2 {
        hull.extend_from_slice(pts);
        return;
    }
    for &p in pts {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    let lower = hull.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
}

/// Signed distance from q to the boundary of the convex polygon `hull` (counter-clockwise):
/// positive inside, negative outside; a point or segment hull has no interior, so the value
/// is minus the distance to it (0 on it).
pub(super) fn signed_margin(hull: &[[f64; 2]], q: [f64; 2]) -> f64 {
    match hull.len() {
        0 => f64::NAN,
        1 => -dist(hull[0], q),
        2 => -seg_dist(hull[0], hull[1], q),
        n => {
            let mut inside = f64::INFINITY;
            let mut is_inside = true;
            for k in 0..n {
                let (a, b) = (hull[k], hull[(k + 1) % n]);
                let d = cross(a, b, q) / dist(a, b);
                if d < 0.0 {
                    is_inside = false;
                    break;
                }
                inside = inside.min(d);
            }
            if is_inside {
                return inside;
            }
            let mut outside = f64::INFINITY;
            for k in 0..n {
                outside = outside.min(seg_dist(hull[k], hull[(k + 1) % n], q));
            }
            -outside
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_collinear_and_duplicate_points() {
        let mut hull = Vec::with_capacity(32);
        // Square with duplicates, an edge midpoint and an interior point.
        let mut pts = vec![
            [1.0, 1.0],
            [-1.0, 1.0],
            [1.0, 1.0],
            [-1.0, -1.0],
            [0.0, -1.0],
            [1.0, -1.0],
            [0.0, 0.0],
            [-1.0, -1.0],
        ];
        convex_hull_into(&mut pts, &mut hull);
        assert_eq!(hull, vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
        assert!((signed_margin(&hull, [0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((signed_margin(&hull, [0.0, 0.9]) - 0.1).abs() < 1e-12);
        assert!((signed_margin(&hull, [4.0, 5.0]) + 5.0).abs() < 1e-12);
        assert_eq!(signed_margin(&hull, [1.0, 0.0]), 0.0);

        // All collinear: the two extremes; nothing is strictly inside.
        let mut pts = vec![[0.0, 0.0], [2.0, 2.0], [1.0, 1.0], [3.0, 3.0], [1.0, 1.0]];
        convex_hull_into(&mut pts, &mut hull);
        assert_eq!(hull, vec![[0.0, 0.0], [3.0, 3.0]]);
        assert_eq!(signed_margin(&hull, [1.5, 1.5]), 0.0);
        assert!((signed_margin(&hull, [1.0, 2.0]) + 0.5f64.sqrt()).abs() < 1e-12);

        // All the same point.
        let mut pts = vec![[1.0, 2.0]; 5];
        convex_hull_into(&mut pts, &mut hull);
        assert_eq!(hull, vec![[1.0, 2.0]]);
        assert!((signed_margin(&hull, [4.0, 6.0]) + 5.0).abs() < 1e-12);

        // A triangle, then a pentagon given clockwise with a collinear vertex.
        let mut pts = vec![[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]];
        convex_hull_into(&mut pts, &mut hull);
        assert_eq!(hull.len(), 3);
        assert!((signed_margin(&hull, [1.0, 0.5]) - 0.5).abs() < 1e-12);
        assert!((signed_margin(&hull, [2.0, 1.5]) - 0.0).abs() < 1e-12);
        let mut pts = vec![
            [0.0, 2.0],
            [2.0, 0.0],
            [1.0, -2.0],
            [0.0, -2.0],
            [-1.0, -2.0],
            [-2.0, 0.0],
        ];
        convex_hull_into(&mut pts, &mut hull);
        assert_eq!(hull.len(), 5);
        assert!(!hull.contains(&[0.0, -2.0]));
    }

    #[test]
    fn the_distance_to_a_segment_is_to_its_nearest_point() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert_eq!(seg_dist(a, b, [1.0, 3.0]), 3.0);
        assert_eq!(seg_dist(a, b, [5.0, 4.0]), 5.0);
        assert_eq!(seg_dist(a, b, [-3.0, -4.0]), 5.0);
        // A segment of zero length is its point.
        assert_eq!(seg_dist(b, b, [5.0, 4.0]), 5.0);
    }

    #[test]
    fn a_hull_without_vertices_has_no_margin() {
        assert!(signed_margin(&[], [0.0, 0.0]).is_nan());
    }
}

//! The speed grid `v_j = v_min + j h`, `j = 0..N`, and the finer check grid.

/// Grid points `v_j = v_min + j h` for `j = 0..=n`, with `h = (gamma - v_min) / n`.
pub fn speeds(v_min: f64, gamma: f64, n: usize) -> Vec<f64> {
    let h = (gamma - v_min) / n as f64;
    // The last point is set to gamma exactly so that rounding never leaves it out of range.
    (0..=n)
        .map(|j| if j == n { gamma } else { v_min + j as f64 * h })
        .collect()
}

/// Where `v` falls on the grid: the interval index `j` and the weight `t ∈ [0, 1]` of `v_{j+1}`.
pub fn locate(grid: &[f64], v: f64) -> Option<(usize, f64)> {
    let (first, last) = (*grid.first()?, *grid.last()?);
    if grid.len() < 2 || !(first..=last).contains(&v) {
        return None;
    }
    let j = match grid.iter().position(|g| *g > v) {
        Some(k) => k.saturating_sub(1),
        None => grid.len() - 2,
    };
    let j = j.min(grid.len() - 2);
    let t = (v - grid[j]) / (grid[j + 1] - grid[j]);
    Some((j, t.clamp(0.0, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_ends_exactly_at_gamma_and_locates_points() {
        let g = speeds(0.0, 5.0, 100);
        assert_eq!(g.len(), 101);
        assert_eq!(g[100], 5.0);
        assert!((g[1] - 0.05).abs() < 1e-15);
        let (j, t) = locate(&g, 0.075).unwrap();
        assert_eq!(j, 1);
        assert!((t - 0.5).abs() < 1e-9);
        assert_eq!(locate(&g, 5.0), Some((99, 1.0)));
        assert_eq!(locate(&g, 5.1), None);
    }
}

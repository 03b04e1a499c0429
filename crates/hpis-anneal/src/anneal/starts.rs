//! The chains' start points (improvement 2, multi-start).

use super::config::AnnealConfig;
use super::space::SearchBox;

/// The centres of `n` equal cells of `[lo, hi]`: never on a bound.
pub fn cell_centres(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| lo + (hi - lo) * (j as f64 + 0.5) / n as f64)
        .collect()
}

/// One start point per chain. With multi-start: the Cartesian product of
/// the per-dimension values (explicit lists, else cell centres), the first
/// dimension varying slowest. Without: the centre of the box.
pub fn start_points(space: &SearchBox, config: &AnnealConfig) -> Vec<Vec<f64>> {
    if !config.improvements.multistart {
        return vec![space.centre()];
    }
    let grid = &config.starts;
    let axes: Vec<Vec<f64>> = (0..space.dimension())
        .map(|i| match grid.explicit.get(i).and_then(Option::as_ref) {
            Some(values) => values.clone(),
            None => cell_centres(
                space.lower()[i],
                space.upper()[i],
                grid.points_per_dimension,
            ),
        })
        .collect();
    let mut points = vec![Vec::new()];
    for axis in &axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                axis.iter().map(move |&v| {
                    let mut q = p.clone();
                    q.push(v);
                    q
                })
            })
            .collect();
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_grid_has_81_points_in_order() {
        let space =
            SearchBox::unnamed(&[(0.0, 3000.0), (0.0, 3000.0), (0.0, 1e4), (0.0, 1e4)]).unwrap();
        let b = vec![980.0, 1960.0, 2940.0];
        let c = vec![2800.0, 5600.0, 8400.0];
        let mut config = AnnealConfig::default();
        config.starts.explicit = vec![Some(b.clone()), Some(b), Some(c.clone()), Some(c)];
        let p = start_points(&space, &config);
        assert_eq!(p.len(), 81);
        assert_eq!(p[0], [980.0, 980.0, 2800.0, 2800.0]);
        assert_eq!(p[1], [980.0, 980.0, 2800.0, 5600.0]);
        assert_eq!(p[80], [2940.0, 2940.0, 8400.0, 8400.0]);
    }

    #[test]
    fn default_grid_uses_cell_centres() {
        let space = SearchBox::unnamed(&[(0.0, 3.0), (-1.0, 1.0)]).unwrap();
        let p = start_points(&space, &AnnealConfig::default());
        assert_eq!(p.len(), 9);
        assert_eq!(p[0], [0.5, -1.0 + 1.0 / 3.0]);
        let mut single = AnnealConfig::default();
        single.improvements.multistart = false;
        assert_eq!(start_points(&space, &single), vec![vec![1.5, 0.0]]);
    }
}

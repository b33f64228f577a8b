//! Cutting the recorded passes at the places they go through into node-to-node edges.

use super::*;

/// What [`Run::cut_edges`] keeps between cuts.
#[derive(Default)]
pub(super) struct CutCache {
    /// The radius the visits were found with; another clears the cache.
    pub(super) radius_m: f64,
    /// Every position at which a place appeared, or which a place left or moved to, in order.
    pub(super) changes: Vec<Vec3>,
    /// Per pass, where it enters places.
    pub(super) passes: Vec<PassVisits>,
    /// Per edge of the last cut, (pass, first sample, last sample).
    pub(super) spans: Vec<(usize, usize, usize)>,
}

/// Where one pass enters places, as found against the places of [`PassVisits::changes_seen`].
pub(super) struct PassVisits {
    /// (sample index, place) at the pass's nearest approach to each place it enters, in order
    /// (consecutive repeats included).
    pub(super) entered: Vec<(usize, usize)>,
    /// The corners of the box around the pass's positions.
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
    /// How many [`CutCache::changes`] the visits account for.
    pub(super) changes_seen: usize,
}

impl PassVisits {
    pub(super) fn find(
        pass: &Pass,
        places: &[Place],
        grid: &PlaceGrid,
        radius_m: f64,
        lever_m: f64,
    ) -> PassVisits {
        let mut entered = Vec::new();
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        let mut current: Option<usize> = None;
        let mut best: Option<(usize, usize, f64)> = None;
        for (si, (_, pose)) in pass.poses.iter().enumerate() {
            lo = lo.inf(&pose.position_m);
            hi = hi.sup(&pose.position_m);
            match (grid.nearest(places, pose, radius_m, lever_m), current) {
                (Some((p, d)), Some(c)) if p == c => {
                    if let Some(b) = &mut best {
                        if d < b.2 {
                            *b = (si, p, d);
                        }
                    }
                }
                (near, _) => {
                    if let Some((i, q, _)) = best.take() {
                        entered.push((i, q));
                    }
                    current = near.map(|(p, _)| p);
                    best = near.map(|(p, d)| (si, p, d));
                }
            }
        }
        if let Some((i, q, _)) = best {
            entered.push((i, q));
        }
        PassVisits {
            entered,
            lo,
            hi,
            changes_seen: 0,
        }
    }

    /// Whether the visits still hold: no change since they were found lies within
    /// `radius_m` of the pass's box.
    pub(super) fn holds(&self, changes: &[Vec3], radius_m: f64) -> bool {
        let r = Vec3::repeat(radius_m);
        let (lo, hi) = (self.lo - r, self.hi + r);
        changes[self.changes_seen.min(changes.len())..]
            .iter()
            .all(|c| (0..3).any(|k| c[k] < lo[k] || c[k] > hi[k]))
    }
}

/// The edge from `from` to `to` cut from samples `a..=b` of pass `pi`.
pub(super) fn edge_between(
    pass: &Pass,
    pi: usize,
    a: usize,
    b: usize,
    from: usize,
    to: usize,
) -> DiscoveredEdge {
    let path: Vec<(f64, Pose)> = pass.poses[a..=b]
        .iter()
        .map(|(t, p)| (t - pass.poses[a].0, *p))
        .collect();
    let length_m = path
        .windows(2)
        .map(|w| (w[1].1.position_m - w[0].1.position_m).norm())
        .sum();
    let duration_s = path.last().map_or(0.0, |p| p.0);
    DiscoveredEdge {
        from,
        to,
        direction: pass.direction,
        probe: pass.probe,
        pass: pi,
        path,
        length_m,
        duration_s,
    }
}

/// The places binned in cubic cells of one query radius, so that the places within that
/// radius of a pose are found in the 27 cells around it instead of among all places.
pub(super) struct PlaceGrid {
    pub(super) cell_m: f64,
    pub(super) cells: HashMap<[i64; 3], Vec<usize>>,
}

impl PlaceGrid {
    pub(super) fn new(places: &[Place], cell_m: f64) -> PlaceGrid {
        let mut grid = PlaceGrid {
            cell_m,
            cells: HashMap::new(),
        };
        for (i, p) in places.iter().enumerate() {
            let k = grid.key(&p.pose.position_m);
            grid.cells.entry(k).or_default().push(i);
        }
        grid
    }

    pub(super) fn key(&self, p: &Vec3) -> [i64; 3] {
        cell_key(p, self.cell_m)
    }

    /// The place nearest to `pose` by [`pose_distance`] and its distance, if one is closer
    /// than `radius_m` (at most the cell size); of equally near places the first.
    pub(super) fn nearest(
        &self,
        places: &[Place],
        pose: &Pose,
        radius_m: f64,
        lever_m: f64,
    ) -> Option<(usize, f64)> {
        debug_assert!(radius_m <= self.cell_m);
        let k = self.key(&pose.position_m);
        let mut best: Option<(usize, f64)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let c = [k[0] + dx, k[1] + dy, k[2] + dz];
                    for &i in self.cells.get(&c).into_iter().flatten() {
                        let p = &places[i].pose;
                        if (pose.position_m - p.position_m).norm_squared() >= radius_m * radius_m {
                            continue;
                        }
                        let d = pose_distance(pose, p, lever_m);
                        if d < radius_m && best.is_none_or(|(j, b)| (d, i) < (b, j)) {
                            best = Some((i, d));
                        }
                    }
                }
            }
        }
        best
    }
}

impl Run<'_> {
    /// Cut every pass at the places it passes into node-to-node edges.
    ///
    /// The tour cuts before every iteration, so the work of earlier cuts is kept in
    /// [`CutCache`]: a pass's visits are found again only where a place was added or moved
    /// within reach of it, and an edge's path is copied again only when its span changed.
    pub(super) fn cut_edges(&mut self) {
        let tol = self.node_tol_m;
        // A pass goes through a place where it comes within half the node tolerance of it, or
        // within the path tolerance: the width within which two passes are one path is also
        // how far off a place a pass through it may run (a bayonet's groove is 2 mm wide, its
        // places 4 mm apart; in mazes half the node tolerance is the larger).
        let radius = (0.5 * tol).max(self.path_tol_m);
        let lever = self.lever_m;
        if self.cuts.radius_m != radius {
            self.cuts = CutCache {
                radius_m: radius,
                ..CutCache::default()
            };
        }
        let mut old: HashMap<(usize, usize, usize), DiscoveredEdge> = self
            .cuts
            .spans
            .drain(..)
            .zip(std::mem::take(&mut self.d.edges))
            .collect();
        let mut edges: Vec<DiscoveredEdge> = Vec::new();
        let mut cut: std::collections::HashSet<(usize, usize)> = Default::default();
        let mut grid: Option<PlaceGrid> = None;
        let passes = std::mem::take(&mut self.d.passes);
        let changes = self.cuts.changes.len();
        for (pi, pass) in passes.iter().enumerate() {
            let fresh = self
                .cuts
                .passes
                .get(pi)
                .is_some_and(|v| v.holds(&self.cuts.changes, radius));
            if !fresh {
                let grid = grid.get_or_insert_with(|| PlaceGrid::new(&self.d.places, radius));
                let visits = PassVisits::find(pass, &self.d.places, grid, radius, lever);
                if pi < self.cuts.passes.len() {
                    self.cuts.passes[pi] = visits;
                } else {
                    self.cuts.passes.push(visits);
                }
            }
            let cached = &mut self.cuts.passes[pi];
            cached.changes_seen = changes;
            // The sequence of (sample index, place) where the pass is nearest to each place it
            // enters, from its start node's place to its end node's.
            let mut visits: Vec<(usize, usize)> = vec![(0, self.d.nodes[pass.from].place)];
            for &(i, q) in &cached.entered {
                if visits.last().map(|v| v.1) != Some(q) {
                    visits.push((i, q));
                }
            }
            let end_place = self.d.nodes[pass.to].place;
            if visits.last().map(|v| v.1) != Some(end_place) {
                visits.push((pass.poses.len().saturating_sub(1), end_place));
            }
            // Map places back to states along the pass: the history grows as it goes.
            let mut from_node = pass.from;
            for w in visits.windows(2) {
                let ((a, _), (b, place)) = (w[0], w[1]);
                let to_node = if place == end_place && b + 1 >= pass.poses.len() {
                    pass.to
                } else {
                    self.find_node(place, from_node)
                };
                if from_node != to_node && cut.insert((from_node, to_node)) {
                    let edge = match old.remove(&(pi, a, b)) {
                        Some(e) => DiscoveredEdge {
                            from: from_node,
                            to: to_node,
                            ..e
                        },
                        None => edge_between(pass, pi, a, b, from_node, to_node),
                    };
                    edges.push(edge);
                    self.cuts.spans.push((pi, a, b));
                }
                from_node = to_node;
            }
        }
        self.d.passes = passes;
        self.d.edges = edges;
    }

    /// The node for `place` reached from `from`, created if needed (cutting can reveal states
    /// that no pass ended in).
    pub(super) fn find_node(&mut self, place: usize, from: usize) -> usize {
        self.node_at(place, from, None, 0.0)
    }
}

//! Maze worlds: a seeded generator of perfect mazes and mazes with loops, and an importer of
//! text grids as maze tools print them.
//!
//! A maze of `cols` × `rows` square cells of `cell_m` becomes a slot world in (x, y) with
//! [`CornerStyle::Square`] corners: cell (r, c) is centred at ((c + 0.5)·cell, (r + 0.5)·cell)
//! m, and every open passage between neighbouring cells is part of a tube between their
//! centres. Straight runs of passages with no side passage are merged into one tube (fewer
//! tubes make contact queries faster); points remain at every junction, corner and dead end,
//! and at the start and goal cells. The clearance is [`GROOVE_CLEARANCE_M`] whatever the cell
//! size: the maze is a groove that guides a peg with 2 mm of play on each side, as in the
//! paper's maze, so that constraint-space following feels the walls. (The shared stepping
//! benchmark's geometry — a 0.02 m sphere between 0.01 m walls in 0.1 m cells, 0.025 m of
//! play — is the built-in `maze10x10`, which sets its clearance explicitly.) The start is cell
//! (0, 0), the goal is `Near` the centre of the far corner cell (rows − 1, cols − 1) with a
//! radius of 0.1·cell.
//!
//! Perfect mazes come from a randomised depth-first search with an explicit stack (no
//! recursion, so 1000 × 1000 works), drawing from `ChaCha8Rng::seed_from_u64(seed)`: the same
//! spec gives the same world, byte for byte once written with [`world_to_ron`]. A perfect maze
//! has exactly cols·rows − 1 passages; `loops` then removes that fraction of the interior walls
//! still standing, each removal adding one cycle.
//!
//! ```
//! use contex::world::{generate_maze, parse_world, world_to_ron, MazeSpec};
//! let spec = MazeSpec { cols: 8, rows: 5, seed: 7, ..MazeSpec::default() };
//! let world = generate_maze(&spec).unwrap();
//! let text = world_to_ron(&world);
//! assert_eq!(parse_world(&text, "maze.ron").unwrap(), world);
//! ```
//!
//! [`world_to_ron`]: crate::world::world_to_ron

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::spec::Coord;
use crate::world::load::WorldError;
use crate::world::schema::{
    ConditionDef, CornerStyle, ExploreDef, MechanismDef, PoseDef, SlotDef, WorldDef,
};

/// Rounds a generated length to whole nanometres, so that cell centres print as `0.35`
/// rather than `0.35000000000000003` (3.5 · 0.1 in floating point); far below any tolerance.
fn nm(v_m: f64) -> f64 {
    (v_m * 1e9).round() / 1e9
}

/// Free play of the peg on each side of a generated maze's centre lines, in m.
pub const GROOVE_CLEARANCE_M: f64 = 0.002;

/// Largest number of cells the generator and the importer accept (2000 × 2000): a bound on
/// memory for sizes a user types.
pub const MAX_MAZE_CELLS: usize = 4_000_000;

/// What maze to generate.
#[derive(Clone, Debug, PartialEq)]
pub struct MazeSpec {
    /// Number of cells along x (default 10).
    pub cols: usize,
    /// Number of cells along y (default 10).
    pub rows: usize,
    /// Seed of the generator's `ChaCha8Rng` (default 0).
    pub seed: u64,
    /// Fraction in [0, 1] of the interior walls left standing by the perfect maze that are
    /// then removed to make cycles (default 0: a perfect maze).
    pub loops: f64,
    /// Cell size in m (default 0.1).
    pub cell_m: f64,
}

impl Default for MazeSpec {
    fn default() -> Self {
        Self {
            cols: 10,
            rows: 10,
            seed: 0,
            loops: 0.0,
            cell_m: 0.1,
        }
    }
}

/// A maze as a grid of cells with open passages: which walls east and south of each cell are
/// open. Cell (r, c) has index r·cols + c; row 0 is at the smallest y.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MazeGrid {
    cols: usize,
    rows: usize,
    open_east: Vec<bool>,
    open_south: Vec<bool>,
}

impl MazeGrid {
    /// A grid of `cols` × `rows` cells with every wall standing.
    pub fn closed(cols: usize, rows: usize) -> Result<MazeGrid, WorldError> {
        check_size(cols, rows)?;
        let n = cols * rows;
        Ok(MazeGrid {
            cols,
            rows,
            open_east: vec![false; n],
            open_south: vec![false; n],
        })
    }

    /// Number of cells along x.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Number of cells along y.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Whether the passage from cell (r, c) to (r, c + 1) is open.
    pub fn is_open_east(&self, r: usize, c: usize) -> bool {
        r < self.rows && c + 1 < self.cols && self.open_east[r * self.cols + c]
    }

    /// Whether the passage from cell (r, c) to (r + 1, c) is open.
    pub fn is_open_south(&self, r: usize, c: usize) -> bool {
        c < self.cols && r + 1 < self.rows && self.open_south[r * self.cols + c]
    }

    /// Opens the passage from (r, c) east (`east`) or south; out-of-grid passages are ignored.
    pub fn open(&mut self, r: usize, c: usize, east: bool) {
        if east && r < self.rows && c + 1 < self.cols {
            self.open_east[r * self.cols + c] = true;
        } else if !east && c < self.cols && r + 1 < self.rows {
            self.open_south[r * self.cols + c] = true;
        }
    }

    /// Number of open passages.
    pub fn passage_count(&self) -> usize {
        let e = (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| (r, c)))
            .filter(|&(r, c)| self.is_open_east(r, c))
            .count();
        let s = (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| (r, c)))
            .filter(|&(r, c)| self.is_open_south(r, c))
            .count();
        e + s
    }

    /// The open neighbours of cell `i` in the order east, south, west, north.
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (r, c) = (i / self.cols, i % self.cols);
        [
            self.is_open_east(r, c).then(|| i + 1),
            self.is_open_south(r, c).then(|| i + self.cols),
            (c > 0 && self.is_open_east(r, c - 1)).then(|| i - 1),
            (r > 0 && self.is_open_south(r - 1, c)).then(|| i - self.cols),
        ]
        .into_iter()
        .flatten()
    }

    /// The cells that can be reached from cell (0, 0).
    pub fn reachable(&self) -> Vec<bool> {
        let mut seen = vec![false; self.cols * self.rows];
        let mut stack = vec![0];
        seen[0] = true;
        while let Some(i) = stack.pop() {
            for j in self.neighbours(i) {
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        seen
    }

    /// The slot world of this maze with cells of `cell_m` (see the module docs).
    pub fn to_world(&self, name: &str, description: &str, cell_m: f64) -> WorldDef {
        let (cols, rows) = (self.cols, self.rows);
        let n = cols * rows;
        let goal_cell = n - 1;
        let degree = |i: usize| self.neighbours(i).count();
        let straight = |i: usize| {
            let (r, c) = (i / cols, i % cols);
            let ew = c > 0 && self.is_open_east(r, c - 1) && self.is_open_east(r, c);
            let ns = r > 0 && self.is_open_south(r - 1, c) && self.is_open_south(r, c);
            degree(i) == 2 && (ew || ns)
        };
        let kept: Vec<bool> = (0..n)
            .map(|i| i == 0 || i == goal_cell || !straight(i))
            .collect();
        let mut index = vec![usize::MAX; n];
        let mut points = Vec::new();
        for i in 0..n {
            if kept[i] {
                index[i] = points.len();
                let (r, c) = (i / cols, i % cols);
                points.push(vec![
                    nm((c as f64 + 0.5) * cell_m),
                    nm((r as f64 + 0.5) * cell_m),
                ]);
            }
        }
        // Each straight run is walked once, from its west or north end, which is always kept.
        let mut tubes = Vec::new();
        for i in (0..n).filter(|&i| kept[i]) {
            let (r, c) = (i / cols, i % cols);
            if self.is_open_east(r, c) {
                let mut j = i + 1;
                while !kept[j] {
                    j += 1;
                }
                tubes.push((index[i], index[j]));
            }
            if self.is_open_south(r, c) {
                let mut j = i + cols;
                while !kept[j] {
                    j += cols;
                }
                tubes.push((index[i], index[j]));
            }
        }
        let explore = ExploreDef {
            node_tolerance_m: nm(0.2 * cell_m),
            ..ExploreDef::default()
        };
        WorldDef {
            name: name.to_string(),
            description: description.to_string(),
            sim: Default::default(),
            robot: Default::default(),
            grasp: Default::default(),
            noise: Default::default(),
            start: PoseDef {
                position_m: [nm(0.5 * cell_m), nm(0.5 * cell_m), 0.0],
                rpy_rad: [0.0; 3],
            },
            mechanism: MechanismDef::Slot(SlotDef {
                coords: vec![Coord::X, Coord::Y],
                lever_m: 0.05,
                clearance_m: GROOVE_CLEARANCE_M,
                corners: CornerStyle::Square,
                points,
                tubes,
                wall: Default::default(),
                hold: Default::default(),
                springs: Vec::new(),
            }),
            gates: Vec::new(),
            goal: ConditionDef::Near {
                point: vec![
                    nm((cols as f64 - 0.5) * cell_m),
                    nm((rows as f64 - 0.5) * cell_m),
                ],
                radius_m: nm(0.1 * cell_m),
            },
            explore,
            tasks: Vec::new(),
            truth: None,
        }
    }
}

fn check_size(cols: usize, rows: usize) -> Result<(), WorldError> {
    let cells = cols.checked_mul(rows);
    match cells {
        Some(n) if (2..=MAX_MAZE_CELLS).contains(&n) && cols >= 1 && rows >= 1 => Ok(()),
        _ => Err(WorldError::MazeSpec {
            field: "cols x rows",
            message: format!(
                "{cols} x {rows} cells (expected at least 2 and at most {MAX_MAZE_CELLS} cells)"
            ),
        }),
    }
}

/// Carves a maze: a perfect maze by randomised depth-first search, then `spec.loops` of the
/// remaining interior walls removed.
pub fn carve_maze(spec: &MazeSpec) -> Result<MazeGrid, WorldError> {
    if !(spec.loops.is_finite() && (0.0..=1.0).contains(&spec.loops)) {
        return Err(WorldError::MazeSpec {
            field: "loops",
            message: format!(
                "must be a fraction, got {} (expected 0 <= loops <= 1)",
                spec.loops
            ),
        });
    }
    let mut grid = MazeGrid::closed(spec.cols, spec.rows)?;
    let (cols, rows) = (spec.cols, spec.rows);
    let n = cols * rows;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut visited = vec![false; n];
    let mut stack = vec![0usize];
    visited[0] = true;
    while let Some(&i) = stack.last() {
        let (r, c) = (i / cols, i % cols);
        let mut options = [(0usize, 0usize, false); 4];
        let mut k = 0;
        // (neighbour, cell whose east/south wall lies between, east?)
        if c + 1 < cols && !visited[i + 1] {
            options[k] = (i + 1, i, true);
            k += 1;
        }
        if r + 1 < rows && !visited[i + cols] {
            options[k] = (i + cols, i, false);
            k += 1;
        }
        if c > 0 && !visited[i - 1] {
            options[k] = (i - 1, i - 1, true);
            k += 1;
        }
        if r > 0 && !visited[i - cols] {
            options[k] = (i - cols, i - cols, false);
            k += 1;
        }
        if k == 0 {
            stack.pop();
            continue;
        }
        // A u32 range keeps the draw identical on 32- and 64-bit targets.
        let (next, wall, east) = options[rng.random_range(0..k as u32) as usize];
        grid.open(wall / cols, wall % cols, east);
        visited[next] = true;
        stack.push(next);
    }
    if spec.loops > 0.0 {
        let mut walls: Vec<(usize, usize, bool)> = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                if c + 1 < cols && !grid.is_open_east(r, c) {
                    walls.push((r, c, true));
                }
                if r + 1 < rows && !grid.is_open_south(r, c) {
                    walls.push((r, c, false));
                }
            }
        }
        let remove = ((spec.loops * walls.len() as f64).round() as usize).min(walls.len());
        // Partial Fisher–Yates: the first `remove` entries become a uniform random subset.
        for i in 0..remove {
            let j = i + rng.random_range(0..(walls.len() - i) as u64) as usize;
            walls.swap(i, j);
            let (r, c, east) = walls[i];
            grid.open(r, c, east);
        }
    }
    Ok(grid)
}

/// Generates a maze world (see the module docs); its name is `maze-COLSxROWS-sSEED` (with
/// `-lLOOPS` for loops).
pub fn generate_maze(spec: &MazeSpec) -> Result<WorldDef, WorldError> {
    if !(spec.cell_m.is_finite() && spec.cell_m > 0.0) {
        return Err(WorldError::MazeSpec {
            field: "cell_m",
            message: format!(
                "must be positive, got {} (expected a cell size in m > 0)",
                spec.cell_m
            ),
        });
    }
    let grid = carve_maze(spec)?;
    let mut name = format!("maze-{}x{}-s{}", spec.cols, spec.rows, spec.seed);
    if spec.loops > 0.0 {
        name.push_str(&format!("-l{}", spec.loops));
    }
    let kind = if spec.loops > 0.0 {
        format!(
            "with {} of the remaining walls removed to make loops",
            spec.loops
        )
    } else {
        "perfect (one path between any two cells)".to_string()
    };
    let description = format!(
        "Generated maze of {} x {} cells of {} m, seed {}, {kind}. Ground truth: the junctions, corners and dead ends of the tube network. Goal: reach the far corner cell ({}, {}) from cell (0, 0).",
        spec.cols,
        spec.rows,
        spec.cell_m,
        spec.seed,
        spec.rows - 1,
        spec.cols - 1
    );
    Ok(grid.to_world(&name, &description, spec.cell_m))
}

/// Parses a text maze grid: '#' is wall, any other character free, in the (2R+1) × (2C+1)
/// layout that maze tools print: lines and columns of even index (from 0) are the wall
/// lattice, odd ones the cells; cell (r, c) is at line 2r+1, column 2c+1 (from 0), and
/// the characters between cells are the walls or passages. Openings in the outer wall (the
/// entrances some tools draw) are ignored: the world has no outside. Every cell must be free
/// and reachable from cell (0, 0). `origin` names the text in errors.
pub fn parse_grid(text: &str, origin: &str) -> Result<MazeGrid, WorldError> {
    let err = |line: usize, col: usize, message: String| WorldError::Grid {
        origin: origin.to_string(),
        line,
        col,
        message,
    };
    let mut lines: Vec<Vec<char>> = text.lines().map(|l| l.chars().collect()).collect();
    while lines
        .last()
        .is_some_and(|l| l.iter().all(|c| c.is_whitespace()))
    {
        lines.pop();
    }
    let Some(first) = lines.first() else {
        return Err(err(
            1,
            1,
            "the grid is empty (expected lines of '#' walls and free cells)".to_string(),
        ));
    };
    let width = first.len();
    for (i, l) in lines.iter().enumerate() {
        if l.len() != width {
            return Err(err(
                i + 1,
                l.len().min(width) + 1,
                format!(
                    "the line has {} characters (expected {width}, like line 1)",
                    l.len()
                ),
            ));
        }
    }
    let height = lines.len();
    if height % 2 == 0 || height < 3 {
        return Err(err(
            height,
            1,
            format!("the grid has {height} lines (expected an odd number 2R+1 >= 3: a wall line, then a cell line and a wall line per row)"),
        ));
    }
    if width % 2 == 0 || width < 3 {
        return Err(err(
            1,
            width.max(1),
            format!("the lines have {width} characters (expected an odd number 2C+1 >= 3: a wall column, then a cell column and a wall column per column)"),
        ));
    }
    let (rows, cols) = ((height - 1) / 2, (width - 1) / 2);
    if rows.checked_mul(cols).is_none_or(|n| n > MAX_MAZE_CELLS) {
        return Err(err(
            1,
            1,
            format!("{cols} x {rows} cells is too large (expected at most {MAX_MAZE_CELLS})"),
        ));
    }
    for (i, l) in lines.iter().enumerate() {
        for (j, &ch) in l.iter().enumerate() {
            let wall = ch == '#';
            if i % 2 == 0 && j % 2 == 0 && !wall {
                return Err(err(
                    i + 1,
                    j + 1,
                    format!("a free character {ch:?} on a corner of the wall lattice (expected '#' wherever line and column are both even, counting from 0)"),
                ));
            }
            if i % 2 == 1 && j % 2 == 1 && wall {
                return Err(err(
                    i + 1,
                    j + 1,
                    format!("cell ({}, {}) is a wall (expected a free character at every cell centre: odd line and column, counting from 0)", i / 2, j / 2),
                ));
            }
        }
    }
    let mut grid = MazeGrid::closed(cols, rows).map_err(|_| {
        err(
            1,
            1,
            format!("{cols} x {rows} cells (expected at least 2 cells)"),
        )
    })?;
    for r in 0..rows {
        for c in 0..cols {
            if c + 1 < cols && lines[2 * r + 1][2 * c + 2] != '#' {
                grid.open(r, c, true);
            }
            if r + 1 < rows && lines[2 * r + 2][2 * c + 1] != '#' {
                grid.open(r, c, false);
            }
        }
    }
    if let Some(i) = grid.reachable().iter().position(|s| !s) {
        let (r, c) = (i / cols, i % cols);
        return Err(err(
            2 * r + 2,
            2 * c + 2,
            format!(
                "cell ({r}, {c}) cannot be reached from cell (0, 0) (expected a connected maze)"
            ),
        ));
    }
    Ok(grid)
}

/// Imports a text maze grid (see [`parse_grid`]) as a slot world with cells of `cell_m`;
/// the world is named after the file stem of `origin`.
pub fn grid_to_world(text: &str, origin: &str, cell_m: f64) -> Result<WorldDef, WorldError> {
    if !(cell_m.is_finite() && cell_m > 0.0) {
        return Err(WorldError::MazeSpec {
            field: "cell_m",
            message: format!("must be positive, got {cell_m} (expected a cell size in m > 0)"),
        });
    }
    let grid = parse_grid(text, origin)?;
    let name = std::path::Path::new(origin)
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("maze-grid");
    let description = format!(
        "Maze of {} x {} cells of {cell_m} m imported from the text grid {origin}. Ground truth: the junctions, corners and dead ends of the tube network. Goal: reach the far corner cell ({}, {}) from cell (0, 0).",
        grid.cols(),
        grid.rows(),
        grid.rows() - 1,
        grid.cols() - 1
    );
    Ok(grid.to_world(name, &description, cell_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_corridor_is_one_tube() {
        let mut g = MazeGrid::closed(5, 1).unwrap();
        for c in 0..4 {
            g.open(0, c, true);
        }
        let w = g.to_world("m", "", 0.1);
        let MechanismDef::Slot(s) = &w.mechanism else {
            unreachable!()
        };
        assert_eq!(s.points.len(), 2);
        assert_eq!(s.tubes, vec![(0, 1)]);
        assert!((s.points[1][0] - 0.45).abs() < 1e-12);
        assert!((s.clearance_m - GROOVE_CLEARANCE_M).abs() < 1e-12);
    }

    #[test]
    fn grid_errors_name_line_and_column() {
        let e = parse_grid("###\n#.#\n##\n", "g.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.txt:3:3:"), "{e}");
        let e = parse_grid("#####\n#.#.#\n#####\n####.\n", "g.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.txt:4:1:"), "{e}");
        let e = parse_grid("#####\n#...#\n##.##\n#.#.#\n#####\n", "g.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.txt:3:3:") && e.contains("corner"), "{e}");
        let e = parse_grid("#####\n#.#.#\n#####\n", "g.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.txt:2:4:") && e.contains("(0, 1)"), "{e}");
        let e = parse_grid("#####\n#.#.#\n#####\n#.#.#\n", "g.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.txt:4:1:") && e.contains("odd"), "{e}");
    }
}

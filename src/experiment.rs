//! What the experiments of `contex learn`, `run` and `results` need beside the learner:
//! hidden state drawn per episode that a report can split by, without the learner seeing it.
//!
//! The door of Simonič 2024 (Sec. 4.2, Fig. 9) is locked or not at random in every episode,
//! and the paper plots its learning curves split by lock state. The simulator draws that
//! state inside [`Sim`] where nothing above `world::` may read it. [`DrawnPlant`] draws it
//! instead, outside the simulator: it holds the world twice, once with the draw forced to
//! "no" and once to "yes" ([`forced_chance`]), picks one at every reset with the world's
//! probability, and remembers which ([`DrawnPlant::draws`]). The learner sees one [`Plant`]
//! as before; the episodes are distributed exactly as the world's own draw would be, and a
//! report can split the learning curve by the draw
//! ([`Runs::curve_where`](crate::learn::Runs::curve_where)).
//!
//! ```
//! use contex::experiment::{chance_of, DrawnPlant};
//! use contex::world::{resolve_world, Plant};
//! let (door, _) = resolve_world("door").unwrap();
//! let p = chance_of(&door).unwrap(); // the probability that the lock is disengaged
//! let mut plant = DrawnPlant::new(&door, 7);
//! for _ in 0..3 {
//!     plant.reset().unwrap();
//! }
//! assert_eq!(plant.draws().len(), 3);
//! assert!(p > 0.0 && p < 1.0);
//! ```
//!
//! # References
//! - M. Simonič, A. Ude, B. Nemec (2024). Hierarchical learning of robotic contact policies.
//!   Robotics and Computer-Integrated Manufacturing 86, 102657.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math::Wrench;
use crate::world::schema::{ConditionDef, WorldDef};
use crate::world::{Measurement, Plant, PlantError, Sim};

/// Every `Chance(p)` of `c`, in order.
fn chances(c: &ConditionDef, out: &mut Vec<f64>) {
    match c {
        ConditionDef::Chance(p) => out.push(*p),
        ConditionDef::Ever(c) | ConditionDef::Not(c) => chances(c, out),
        ConditionDef::Any(cs) | ConditionDef::All(cs) => cs.iter().for_each(|c| chances(c, out)),
        _ => {}
    }
}

/// The probability p of the world's one per-episode draw (`Chance(p)` in a gate), if it has
/// exactly one; `None` for none or several.
pub fn chance_of(world: &WorldDef) -> Option<f64> {
    let mut ps = Vec::new();
    for g in &world.gates {
        chances(&g.open_when, &mut ps);
    }
    match ps[..] {
        [p] => Some(p),
        _ => None,
    }
}

/// `world` with every per-episode draw (`Chance(p)` in a gate) forced to `p` = 0 (`value`
/// false) or 1 (true), if it has any: the door locked in every episode, or unlocked in every
/// episode.
pub fn forced_chance(world: &WorldDef, value: bool) -> Option<WorldDef> {
    fn force(c: &mut ConditionDef, p: f64) -> bool {
        match c {
            ConditionDef::Chance(x) => {
                *x = p;
                true
            }
            ConditionDef::Ever(c) | ConditionDef::Not(c) => force(c, p),
            ConditionDef::Any(cs) | ConditionDef::All(cs) => {
                cs.iter_mut().fold(false, |acc, c| force(c, p) | acc)
            }
            _ => false,
        }
    }
    let mut w = world.clone();
    let p = if value { 1.0 } else { 0.0 };
    let found = w
        .gates
        .iter_mut()
        .fold(false, |acc, g| force(&mut g.open_when, p) | acc);
    found.then_some(w)
}

/// A world whose one per-episode draw is made here rather than in the simulator, and
/// remembered (module docs).
#[derive(Debug)]
pub struct DrawnPlant<P> {
    /// The world with the draw forced to no (index 0) and to yes (1).
    plants: [P; 2],
    p: f64,
    rng: ChaCha8Rng,
    current: usize,
    draws: Vec<bool>,
    /// Whether the world has a draw to record.
    drawn: bool,
}

impl DrawnPlant<Sim> {
    /// Simulators of `world` with its one draw ([`chance_of`]) forced both ways, seeded
    /// from `seed` (their noise, and the draw). A world without exactly one draw is
    /// simulated as it is, as `Sim::new(world, seed)` would, and records no draws.
    ///
    /// The "no" simulator is seeded with `seed`, the "yes" one with a seed drawn from
    /// `seed`: seeded alike, the first episode drawn yes would replay the sensor noise of
    /// the first episode drawn no, sample for sample.
    pub fn new(world: &WorldDef, seed: u64) -> DrawnPlant<Sim> {
        let mut seeds = ChaCha8Rng::seed_from_u64(seed);
        seeds.set_stream(4);
        let yes_seed = seeds.next_u64();
        let forced = |v, seed| forced_chance(world, v).map(|w| Sim::new(&w, seed));
        match (
            chance_of(world),
            forced(false, seed),
            forced(true, yes_seed),
        ) {
            (Some(p), Some(no), Some(yes)) => DrawnPlant::with_plants([no, yes], p, seed),
            _ => {
                let mut plain = DrawnPlant::with_plants(
                    [Sim::new(world, seed), Sim::new(world, seed)],
                    0.0,
                    seed,
                );
                plain.drawn = false;
                plain
            }
        }
    }
}

impl<P: Plant> DrawnPlant<P> {
    /// Plants of one world with its draw forced to no (`plants[0]`) and to yes
    /// (`plants[1]`), yes drawn with probability `p` at every reset from an RNG seeded with
    /// `seed`. The episode before the first reset is on `plants[0]`.
    pub fn with_plants(plants: [P; 2], p: f64, seed: u64) -> DrawnPlant<P> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(3);
        DrawnPlant {
            plants,
            p,
            rng,
            current: 0,
            draws: Vec::new(),
            drawn: true,
        }
    }

    /// The draw of every episode begun so far (one per reset), in order: `true` where the
    /// world's `Chance` came true (the door unlocked). Empty for a world without a draw.
    pub fn draws(&self) -> &[bool] {
        &self.draws
    }

    /// Whether the world has a draw ([`chance_of`]).
    pub fn is_drawn(&self) -> bool {
        self.drawn
    }
}

impl<P: Plant> Plant for DrawnPlant<P> {
    fn step(&mut self, command: &Wrench) -> Result<Measurement, PlantError> {
        self.plants[self.current].step(command)
    }

    fn measurement(&self) -> Measurement {
        self.plants[self.current].measurement()
    }

    fn control_period_s(&self) -> f64 {
        self.plants[self.current].control_period_s()
    }

    fn reset(&mut self) -> Result<Measurement, PlantError> {
        if self.drawn {
            let yes = self.rng.random::<f64>() < self.p;
            self.current = usize::from(yes);
            self.draws.push(yes);
        }
        self.plants[self.current].reset()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::resolve_world;

    #[test]
    fn the_door_has_one_draw_and_the_maze_none() {
        let (door, _) = resolve_world("door").unwrap();
        let (maze, _) = resolve_world("maze").unwrap();
        assert_eq!(chance_of(&maze), None);
        assert!(forced_chance(&maze, true).is_none());
        let p = chance_of(&door).unwrap();
        assert!(p > 0.0 && p < 1.0, "{p}");
        assert_eq!(chance_of(&forced_chance(&door, true).unwrap()), Some(1.0));
        assert_eq!(chance_of(&forced_chance(&door, false).unwrap()), Some(0.0));
        let mut plain = DrawnPlant::new(&maze, 3);
        plain.reset().unwrap();
        assert!(!plain.is_drawn());
        assert!(plain.draws().is_empty());
    }

    /// The draws follow p: over 2000 resets with p = 0.5 the share of yes is within 0.05 of
    /// it (4.5 standard deviations), the same seed gives the same draws, and each episode
    /// runs on the plant its draw names.
    #[test]
    fn draws_follow_p_and_the_seed() {
        let (door, _) = resolve_world("door").unwrap();
        let mut a = DrawnPlant::new(&door, 11);
        a.p = 0.5;
        let mut b = DrawnPlant::new(&door, 11);
        b.p = 0.5;
        for _ in 0..2000 {
            a.reset().unwrap();
            b.reset().unwrap();
            assert_eq!(a.current, usize::from(*a.draws.last().unwrap()));
        }
        assert_eq!(a.draws(), b.draws());
        let yes = a.draws().iter().filter(|&&d| d).count() as f64 / 2000.0;
        assert!((yes - 0.5).abs() < 0.05, "{yes}");
    }

    /// The two simulators do not share a noise stream: the first episode on each measures
    /// other noise, though both start at rest in the same pose.
    #[test]
    fn the_locked_and_the_unlocked_door_measure_other_noise() {
        let (door, _) = resolve_world("door").unwrap();
        let mut plant = DrawnPlant::new(&door, 5);
        let [no, yes] = &mut plant.plants;
        let (a, b) = (no.reset().unwrap(), yes.reset().unwrap());
        assert_ne!(a.wrench, b.wrench);
        assert_ne!(a.pose.position_m, b.pose.position_m);
    }
}

//! `Sim::step` allocates nothing: a counting global allocator (this test binary only) checks
//! the built-in slot and chain worlds under the CSF controller.

#[path = "common/alloc_counter.rs"]
mod alloc_counter;
use alloc_counter::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

use contex::control::CsfController;
use contex::graph::csf_config_for_world;
use contex::world::{resolve_world, Plant, Sim};

#[test]
fn plant_and_controller_steps_do_not_allocate() {
    for name in [
        "maze",
        "maze-locked",
        "door",
        "gearbox",
        "bayonet",
        "maze10x10",
    ] {
        let (def, _) = resolve_world(name).unwrap();
        let mut sim = Sim::new(&def, 1);
        // The world's own controller (the bayonet's light tool axis needs its lever-scaled
        // rotational gains).
        let mut ctl =
            CsfController::new(&csf_config_for_world(&def), sim.control_period_s()).unwrap();
        let mut m = sim.measurement();
        ctl.reset(&m, "+x".parse().unwrap()).unwrap();
        ctl.set_probe("+n".parse().unwrap());
        let before = allocations();
        for _ in 0..3000 {
            let w = ctl.command(&m);
            m = match sim.step(&w) {
                Ok(m) => m,
                Err(e) => panic!("{name}: {e}"),
            };
        }
        assert_eq!(allocations() - before, 0, "{name} allocated while stepping");
        // A reset (once per episode) may allocate; stepping after it must not.
        m = sim.reset().unwrap();
        let before = allocations();
        for _ in 0..100 {
            m = sim.step(&ctl.command(&m)).unwrap();
        }
        assert_eq!(allocations() - before, 0, "{name} allocated after a reset");
    }
}

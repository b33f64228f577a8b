"""MuJoCo's C loop on the shared 10x10 maze, for `contex bench --peers DIR`.

The model, keyframe and constant control are those of the peers kit's w2_mujoco.py
("c1_const_mj_step_nstep_C_loop") and w2c_overhead.py: a sphere on x/y slides among 121 wall
boxes, 1 ms step, `mj_step(m, d, nstep=N)` from the kit's maze.py. Timed in this thread's CPU
time (time.thread_time, which does not grow while other processes hold the cores) and in wall
time. Prints one JSON line.

usage: python mujoco_maze.py KIT_BENCH_DIR [nsteps=200000] [reps=3]
"""
import json
import sys
import time

sys.path.insert(0, sys.argv[1])
import maze as M  # noqa: E402  (the kit's maze generator and MJCF builder)
import mujoco  # noqa: E402

NSTEP = int(sys.argv[2]) if len(sys.argv) > 2 else 200_000
REPS = int(sys.argv[3]) if len(sys.argv) > 3 else 3
m = mujoco.MjModel.from_xml_string(M.mjcf(M.gen_maze(), "motor"))
cpu, wall = [], []
for _ in range(REPS):
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    d.ctrl[:] = (2.0, 1.0)
    c0, w0 = time.thread_time(), time.perf_counter()
    mujoco.mj_step(m, d, nstep=NSTEP)
    cpu.append(time.thread_time() - c0)
    wall.append(time.perf_counter() - w0)
print(json.dumps({
    "mujoco": mujoco.__version__,
    "walls": m.ngeom - 1,
    "timestep_s": m.opt.timestep,
    "steps": NSTEP,
    "cpu_steps_per_s": NSTEP / min(cpu),
    "wall_steps_per_s": NSTEP / min(wall),
}))

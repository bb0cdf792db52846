"""Runs the crumpling sequence, detects settling and rejects unstable simulations.

The loop steps MuJoCo with force-only actions from simgen.crumple and stops as soon as
every towel vertex (and clutter object) has been slower than a threshold for a hold
time, which is where most of the speed comes from: a typical sample settles in 2-4 s of
simulated time instead of a fixed budget. A simulation that produces NaN (MuJoCo then
resets the state and raises a warning, which is checked), explodes, sinks into the
table, leaves the table or does not settle in time is reported with a reason, never
raised.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from simgen.config import CrumpleConfig
from simgen.crumple import Grasp, Push, air_pushes, fold_action, ground_actions, hang_grasp, initial_pose
from simgen.primitives import ANCHORED, PLANNERS, TOWARD_TABLE_CENTRE, anchor
from simgen.scene import Scene

GRAVITY = 9.81
_CHECK_EVERY = 5


@dataclass
class SimulationResult:
    ok: bool
    reason: str | None
    steps: int
    sim_time_s: float
    actions: list[dict] = field(default_factory=list)
    start_pose: dict = field(default_factory=dict)
    folds: int = 0
    #: the state where a recipe passed its waypoint (see :meth:`CrumpleSimulation.execute`)
    waypoint: dict | None = None


class _Unstable(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class CrumpleSimulation:
    """Drives one scene through one crumple mode; see :meth:`run`."""

    def __init__(self, scene: Scene, cfg: CrumpleConfig, yaw_range_deg: tuple[float, float] = (0.0, 360.0)) -> None:
        self.scene = scene
        self.cfg = cfg
        self.yaw_range_deg = yaw_range_deg
        self.model, self.data, self.cloth = scene.model, scene.data, scene.cloth
        self.mass = float(scene.spec.towel.mass_kg)
        self.weight = self.mass * GRAVITY
        self.steps = 0
        #: CPU seconds per primitive (and lay_down, settle), for benchmarks only: never in meta
        self.primitive_cpu: dict[str, float] = {}
        self._still = 0
        self._snapshot: np.ndarray | None = None
        self._half = np.asarray(scene.spec.table_half_size_m)

    # ------------------------------------------------------------------ the sequence
    def run(self, rng: np.random.Generator, mode: str) -> SimulationResult:
        cfg = self.cfg
        start, start_meta = initial_pose(rng, self.cloth, mode, cfg, self.yaw_range_deg)
        pushes: list[Push] = air_pushes(rng, self.cloth, cfg, self.weight) if mode in ("drop", "crumple") else []
        grasps: list[Grasp] = [hang_grasp(rng, self.cloth, cfg)] if mode == "hang_drop" else []
        if grasps:  # held above the table centre (plus jitter), as a person would hold it
            held = start[grasps[0].patches[0]].mean(0)
            start[:, :2] += np.asarray(start_meta["xy_m"]) - held[:2]
        self.cloth.set_positions(self.data, start)
        mujoco.mj_forward(self.model, self.data)
        folds_total = int(rng.integers(cfg.fold_count_range[0], cfg.fold_count_range[1] + 1)) if mode == "fold" else 0
        folds_done = 0
        landed = mode == "flat"
        planned = mode == "flat"
        record = [p.as_meta() for p in pushes] + [g.as_meta() for g in grasps]
        relaxing = False
        self.model.opt.iterations = self.cfg.physics.motion_iterations
        try:
            while True:
                t = self.data.time
                if t > cfg.settle.max_time_s:
                    return self._result(False, "not_settled", record, start_meta, folds_done)
                if not landed and t > 0.3 and all(g.end < t for g in grasps):
                    pos = self.cloth.positions(self.data)
                    landed = pos[:, 2].min() < 0.03 and self._max_speed() < 0.6
                if landed and not planned:
                    new = ground_actions(rng, self.cloth, self.cloth.positions(self.data), mode, cfg, t + 0.05)
                    grasps += new
                    record += [g.as_meta() for g in new]
                    planned = True
                    folds_done += sum(g.kind.startswith("fold") for g in new)
                if planned and folds_done < folds_total and all(g.end + 0.3 < t for g in grasps):
                    axis = 1 - int(grasps[-1].kind.endswith("y")) if grasps else 0
                    new = [fold_action(rng, self.cloth, self.cloth.positions(self.data), axis, t + 0.05,
                                       cfg.fold_fraction_range)]
                    grasps += new
                    record += [g.as_meta() for g in new]
                    folds_done += 1
                active = self._apply_forces(t, pushes, grasps)
                done = planned and not active and folds_done >= folds_total and all(g.end < t for g in grasps)
                if done and not relaxing:
                    self._relax()
                    relaxing = True
                if done and all(g.end + 0.1 < t for g in grasps) and self._settled():
                    break
                self._step()
        except _Unstable as err:
            return self._result(False, err.reason, record, start_meta, folds_done)
        reason = self._final_check()
        return self._result(reason is None, reason, record, start_meta, folds_done)

    # ------------------------------------------------------------------ primitive sequences
    def lay_down(self, rng: np.random.Generator) -> SimulationResult:
        """Drop the towel nearly flat from a few centimetres and wait until it lies still.

        The start of every recipe: a person spreads a towel on the table before arranging it.
        The landed state can be saved with :meth:`snapshot` and restored for a retry.
        """
        clock = time.process_time()
        start, start_meta = initial_pose(rng, self.cloth, "laid", self.cfg, self.yaw_range_deg)
        self.cloth.set_positions(self.data, start)
        mujoco.mj_forward(self.model, self.data)
        self.model.opt.iterations = self.cfg.physics.motion_iterations
        self._still, self._snapshot = 0, None
        try:
            while not (self.data.time > 0.1 and self._settled()):
                if self.data.time > self.cfg.settle.max_time_s:
                    return self._result(False, "not_settled", [], start_meta, 0)
                self.data.xfrc_applied[:] = 0
                self._step()
        except _Unstable as err:
            return self._result(False, err.reason, [], start_meta, 0)
        self._charge(["lay_down"], clock)
        return self._result(True, None, [], start_meta, 0)

    def _charge(self, names: list[str], since: float) -> float:
        now = time.process_time()
        for name in names:
            self.primitive_cpu[name] = self.primitive_cpu.get(name, 0.0) + (now - since) / len(names)
        return now

    def snapshot(self) -> dict:
        """Everything a retry must start from: MuJoCo's full integration state (positions,
        velocities, warm start, plastic strain, time), the solver settings a sequence changes,
        and the step counter (the settling windows are phased on it)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION | mujoco.mjtState.mjSTATE_PLASTIC
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return dict(state=state, spec=spec, damping=self.model.dof_damping.copy(),
                    iterations=int(self.model.opt.iterations), steps=self.steps)

    def restore(self, saved: dict) -> None:
        mujoco.mj_setState(self.model, self.data, saved["state"], saved["spec"])
        self.data.xfrc_applied[:] = 0
        self.model.dof_damping[:] = saved["damping"]
        self.model.opt.iterations = saved["iterations"]
        self.steps = saved["steps"]
        self._still, self._snapshot = 0, None
        mujoco.mj_forward(self.model, self.data)

    def execute(self, rng: np.random.Generator, steps: list[list[tuple[str, dict]]],
                worth_settling: Callable[[], bool] | None = None,
                waypoint: tuple[int, Callable[[int], bool]] | None = None) -> SimulationResult:
        """Run primitive steps in order (each planned from the state when it starts), then settle.

        A step's primitives run together; the next step starts once its grasps have ended
        and the towel has slowed down (or after ``step_pause_max_s``). ``worth_settling``
        is asked once the last step is done and the towel has slowed down
        (``settle.check_speed_m_s``, or after ``settle.check_after_max_s``): when it says no
        (the towel is clearly not where the caller wants it), the result is ``abandoned``
        without paying for the rest of settling.

        ``waypoint`` is (k, passed): once the first k steps are done and the towel has slowed
        down as for ``worth_settling``, ``passed(folds so far)`` is asked; when it says yes the
        state is kept in the result's ``waypoint`` (a :meth:`snapshot` with the actions and
        folds so far), and a retry can :meth:`restore` it and run only the remaining steps.
        """
        cfg = self.cfg
        record: list[dict] = []
        grasps: list[Grasp] = []
        folds = 0
        kept: dict | None = None
        t_budget = self.data.time + cfg.settle.max_time_s
        self.model.opt.iterations = cfg.physics.motion_iterations
        clock = time.process_time()
        try:
            for done, step in enumerate(steps):
                t0 = self.data.time + 0.02
                positions = self.cloth.positions(self.data)
                current: list[Grasp] = []
                for hand, (name, kwargs) in enumerate(step):
                    if name in TOWARD_TABLE_CENTRE:  # e.g. folds: never over the table's edge
                        kwargs = dict(kwargs, toward=np.asarray(self.scene.spec.table_centre_xy))
                    planned, meta = PLANNERS[name](rng, self.cloth, positions, t0 + 0.05 * hand, **kwargs)
                    current += planned
                    record.append(meta)
                    folds += name == "fold"
                if any(name in ANCHORED for name, _ in step):
                    current.append(anchor(self.cloth, positions, current))
                grasps += current
                end = max(g.end for g in current)
                while self.data.time < end or (self.data.time < end + cfg.step_pause_max_s
                                               and self._max_speed() > cfg.step_pause_speed_m_s):
                    if self.data.time > t_budget:
                        return self._result(False, "not_settled", record, {}, folds, kept)
                    self._apply_forces(self.data.time, [], current)
                    self._step()
                clock = self._charge([name for name, _ in step], clock)
                if waypoint is not None and done + 1 == waypoint[0]:
                    kept = self._keep_waypoint(waypoint[1], record, folds)
            self.data.xfrc_applied[:] = 0
            self._relax()
            self._still, self._snapshot = 0, None
            if worth_settling is not None:
                # measured: half of the fold_2x tries abandoned in mid-air would have reached fold_2x
                self._slow_down()
                if not worth_settling():
                    self._charge(["abandoned"], clock)
                    return self._result(False, "abandoned", record, {}, folds, kept)
            while not self._settled():
                if self.data.time > t_budget:
                    return self._result(False, "not_settled", record, {}, folds, kept)
                self._step()
            self._charge(["settle"], clock)
        except _Unstable as err:
            return self._result(False, err.reason, record, {}, folds, kept)
        reason = self._final_check()
        return self._result(reason is None, reason, record, {}, folds, kept)

    def _slow_down(self) -> None:
        """Step until the towel is slower than ``settle.check_speed_m_s`` (at most
        ``settle.check_after_max_s``): judged in mid-air, a flap still falling onto the corners
        it will cover reads as the wrong class."""
        check_by = self.data.time + self.cfg.settle.check_after_max_s
        while self.data.time < check_by and self._max_speed() > self.cfg.settle.check_speed_m_s:
            self._step()

    def _keep_waypoint(self, passed: Callable[[int], bool], record: list[dict], folds: int) -> dict | None:
        """A snapshot of a slowed-down state that ``passed`` accepts, else None."""
        self.data.xfrc_applied[:] = 0
        self._slow_down()
        if not passed(folds):
            return None
        return dict(state=self.snapshot(), actions=[dict(m) for m in record], folds=folds)

    def settle_clutter(self) -> str | None:
        """Step after clutter was placed until everything rests; returns a rejection reason or None."""
        self._still, self._snapshot = 0, None
        if self.cfg.settle.clutter_solver == "Newton":
            # objects up to ~500x a cloth vertex's mass resting on the cloth: Newton copes with
            # such mass ratios better than a short CG solve
            self.model.opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
            self.model.opt.tolerance = self.cfg.settle.clutter_tolerance
        t_end = self.data.time + self.cfg.settle.clutter_max_time_s
        try:
            mujoco.mj_forward(self.model, self.data)
            while True:
                if self.data.time > t_end:
                    return "not_settled"
                self.data.xfrc_applied[:] = 0
                if self.data.time > 0.1 and self._settled():
                    break
                self._step()
        except _Unstable as err:
            return err.reason
        return self._final_check()

    # ------------------------------------------------------------------ pieces
    def _apply_forces(self, t: float, pushes: list[Push], grasps: list[Grasp]) -> bool:
        d = self.data
        d.xfrc_applied[:] = 0
        active = False
        bodies = self.cloth.bodies
        for p in pushes:
            if p.start <= t < p.start + p.duration:
                d.xfrc_applied[bodies[p.vertices], :3] += p.force / len(p.vertices)
                active = True
        wn = self.cfg.grasp_frequency_rad_s
        for g in grasps:
            if not (g.start <= t < g.end):
                continue
            active = True
            pos = self.cloth.positions(d)
            vel = self.cloth.velocities(d)
            if g.origin is None:
                g.origin = [pos[patch].copy() for patch in g.patches]
            k = g.stiffness_scale
            kp, kd = self.mass * (wn * k) ** 2, 2.0 * 0.8 * self.mass * wn * k
            cap = self.cfg.grasp_force_cap_weights * g.force_scale * self.weight / len(g.patches)
            for hand, patch in enumerate(g.patches):
                force = (kp * (g.targets(t, hand) - pos[patch]) - kd * vel[patch]) / len(patch)
                total = np.linalg.norm(force.sum(0))
                if total > cap:
                    force *= cap / total
                d.xfrc_applied[bodies[patch], :3] += force
        return active

    def _relax(self) -> None:
        """Settling phase: full solver accuracy and higher vertex damping (see SettleConfig)."""
        self.model.opt.iterations = self.cfg.physics.iterations
        rate = self.cfg.settle.relax_damping_per_s
        masses = self.model.body_mass[self.cloth.bodies]
        current = self.model.dof_damping[self.cloth.dof_index]
        self.model.dof_damping[self.cloth.dof_index] = np.maximum(current, (masses * rate)[:, None])

    def _step(self) -> None:
        mujoco.mj_step(self.model, self.data)
        self.steps += 1
        if self.steps % _CHECK_EVERY:
            return
        d = self.data
        bad = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)
        if any(d.warning[w].number > 0 for w in bad) or not np.isfinite(d.qvel).all() \
                or not np.isfinite(d.qpos).all():
            raise _Unstable("nan")
        pos = self.cloth.positions(d)
        if np.abs(d.qvel).max() > self.cfg.settle.explode_speed_m_s or np.abs(pos).max() > 5.0 \
                or d.warning[mujoco.mjtWarning.mjWARN_INERTIA].number > 0:
            raise _Unstable("exploded")
        if pos[:, 2].min() < -0.2:  # fell through or off; smaller sinkage is judged once settled
            raise _Unstable("off_table" if self._outside_table(pos) else "penetration")

    def _max_speed(self) -> float:
        v = self.cloth.velocities(self.data)
        speed = float(np.sqrt((v * v).sum(1)).max())
        if len(self.scene.clutter_bodies):
            active = self.model.body_gravcomp[self.scene.clutter_bodies] == 0
            if active.any():
                lin = np.array([self.data.qvel[a:a + 3] for a in self.scene.clutter_dof[active]])
                speed = max(speed, float(np.linalg.norm(lin, axis=1).max()))
        return speed

    def _settled(self) -> bool:
        """True once every towel vertex and placed object moved less than the threshold speed
        times the hold time over two consecutive hold windows. Window displacement, not the
        instantaneous speed, so contact jitter of a single vertex does not count as motion."""
        window = max(1, int(round(self.cfg.settle.hold_time_s / self.model.opt.timestep)))
        if self.steps % window:
            return False
        snapshot = np.concatenate([self.cloth.positions(self.data), self.scene.clutter_positions()])
        previous, self._snapshot = getattr(self, "_snapshot", None), snapshot
        if previous is None or previous.shape != snapshot.shape:
            self._still = 0
            return False
        moved = float(np.linalg.norm(snapshot - previous, axis=1).max())
        limit = self.cfg.settle.speed_threshold_m_s * self.cfg.settle.hold_time_s
        self._still = self._still + 1 if moved < limit else 0
        return self._still >= 2

    def _outside_table(self, pos: np.ndarray) -> bool:
        """Any point (N, 3) beyond the table edge; the table may be offset (SceneSpec.table_centre_xy)."""
        centre = np.asarray(self.scene.spec.table_centre_xy)
        return bool((np.abs(pos[:, :2] - centre) > self._half[None]).any())

    def _final_check(self) -> str | None:
        """A rejection reason for the settled state, or None. A towel that sank into the table
        or into itself is first pushed out (:meth:`_rescue_penetration`): cheaper than
        simulating the sample again, which is what a rejection costs."""
        reason = self._judge()
        if reason == "penetration" and self.cfg.settle.rescue_max_time_s > 0:
            reason = self._rescue_penetration() or self._judge()
        return reason

    def _rescue_penetration(self) -> str | None:
        """Settle again with stiff contacts and a short step, then restore the settings.

        Measured on the default config (seed 7, simgen 2.3): 52 of 460 attempts (11 %) ended
        with cloth vertices 3-9 mm inside the table under a stack of layers, where the soft
        contact (a 15 ms time constant at 7.5 ms steps) gives way; a 2.5 ms step with a 5 ms
        time constant pushed all 8 of 8 such states back out (cloth 1-2 mm above the top)
        in 0.2-1.0 s of CPU. Returns a rejection reason when the rescue itself fails."""
        m, settle = self.model, self.cfg.settle
        saved = (m.opt.timestep, m.geom_solref.copy(), m.flex_solref.copy())
        m.opt.timestep = min(m.opt.timestep, settle.rescue_timestep_s)
        m.geom_solref[:, 0] = np.minimum(m.geom_solref[:, 0], settle.rescue_solref_timeconst_s)
        m.flex_solref[:, 0] = np.minimum(m.flex_solref[:, 0], settle.rescue_solref_timeconst_s)
        self._still, self._snapshot = 0, None
        t_end = self.data.time + settle.rescue_max_time_s
        try:
            while not self._settled():
                if self.data.time > t_end:
                    return "penetration"
                self._step()
        except _Unstable as err:
            return err.reason
        finally:
            m.opt.timestep = saved[0]
            m.geom_solref[:] = saved[1]
            m.flex_solref[:] = saved[2]
            self._still, self._snapshot = 0, None
        return None

    def _judge(self) -> str | None:
        pos = self.cloth.positions(self.data)
        if self._outside_table(pos):
            return "off_table"
        tol = self.cfg.settle.penetration_tolerance_m
        if pos[:, 2].min() < -tol:
            return "penetration"
        d = self.data
        if d.ncon and d.contact.dist[:d.ncon].min() < -tol:
            return "penetration"
        clutter = self.scene.clutter_positions()
        active = self.model.body_gravcomp[self.scene.clutter_bodies] == 0 if len(clutter) else []
        if len(clutter) and np.any(active) and self._outside_table(clutter[active]):
            return "off_table"
        return None

    def _result(self, ok, reason, record, start_meta, folds, waypoint=None) -> SimulationResult:
        return SimulationResult(ok=ok, reason=reason, steps=self.steps, sim_time_s=float(self.data.time),
                                actions=record, start_pose=start_meta, folds=folds, waypoint=waypoint)

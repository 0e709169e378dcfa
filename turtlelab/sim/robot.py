"""The simulated TurtleBot3 Burger: the robot contract over an exact 2D world.

Each ``sleep(dt)`` advances simulated time in internal steps of 10 ms. In each step:

1. The wheels track the commanded wheel speeds  v_l = v - L w,  v_r = v + L w  exactly;
   the encoders measure them.
2. On the floor each wheel moves at its encoder speed times (true radius / nominal radius)
   times (1 + slip), and the body moves at  v = (v_r + v_l) / 2,  w = (v_r - v_l) / (2 L_true):
   an exact arc per step (``kinematics.integrate_poses``).
3. The gyro reads w + bias + white noise; its integral is the IMU yaw.
4. Odometry integrates the encoder distance along the IMU yaw, as the Burger's own node does.
5. If the footprint would touch anything anywhere along the step's arc (a swept test, so
   no speed tunnels through a wall), the robot stops at the first contact (found by
   bisection) and a "collision" event is recorded; it never passes through.

The LiDAR completes a revolution every 0.2 s (the LDS-01; ``lidar="lds02"``: every 1/6 to 1/5 s,
240-260 beams each, see ``turtlelab.sim.lidar``); ``scan()`` returns the latest one, cast
exactly from the pose at that moment (lazily, on first request).

Simulator-only extras, which a real robot does not have: ``true_pose()`` (also in the
contract, None on a robot), ``place()``, ``reset()``, ``world``.
"""

from __future__ import annotations

import math
import numpy as np

from .._validate import pose_array
from ..contract import Robot
from ..errors import ConfigError
from ..frames import robot_to_world, wrap_angle
from ..kinematics import integrate_pose, unicycle_to_wheels
from ..readings import Imu, Odometry
from ..readings import Scan
from ..spec import BURGER, LAB_LIMITS, LidarSpec, Limits, RobotSpec, lidar_named
from ..footprint import clearance_m, footprint_clearance_m, footprints_touch
from ..geometry import distance_to_shapes_m
from .lidar import Revolution, RevolutionSource
from .noise import SimNoise
from .raycast import WorldRays
from ..world import World, load_world

__all__ = ["SimRobot", "SUBSTEP_S"]

SUBSTEP_S = 0.01  # internal integration step [s]
_BISECTION_STEPS = 16  # contact found to within 2^-16 of one internal step
_SWEEP_TOLERANCE_M = 1e-4  # an arc this short (any point's travel) between free poses counts as free: overlap < 0.05 mm
_BOUND_SLACK_M = 1e-9  # a remembered clearance bound must beat the margin by this much to be trusted
_EPS = np.finfo(float).eps
_GRID_CELL_M = 0.05  # the clearance grid's cells: a bound at most a half diagonal (3.5 cm) below the clearance
_GRID_MAX_PAIRS = 200_000  # cells x shapes at most: larger or busier worlds get larger cells (the grid takes milliseconds)
_GYRO_OWED_MAX = 1000  # sleeps whose gyro readings wait to be added to the IMU's yaw, at most


def _arcs(start, v_mps, w_radps, dt_s: float, *, every: bool = True):
    """The poses (x, y, theta) after each arc from ``start`` = (x, y, theta): ``kinematics.integrate_poses``;
    with ``every=False`` the last pose only.

    Arc k is driven at ``v_mps[k]``, ``w_radps[k]`` (lists of floats) for ``dt_s``: its length is
    d_k = v_k dt and it turns by dtheta_k = w_k dt (products taken here, as the caller's lists would). For
    the ten arcs of one ``sleep`` plain floats beat numpy's per-call cost; the operations are
    integrate_poses' own, in its order (the running sums are its cumsums, started at -0.0,
    which adds nothing, not even a sign), so the bits are too:
        theta'_k = theta + sum_{j <= k} dtheta_j
        x'_k = x + sum_{j <= k} d_j cos(theta'_j - dtheta_j / 2) sinc(dtheta_j / 2)   (y: sin)
    and theta'_k wrapped to (-pi, pi] as ``frames.wrap_angle`` does. The first k + 1 arcs
    give the first k + 1 poses, bit for bit, whatever follows them.
    """
    x, y, theta = start
    cos, sin, pi, two_pi = math.cos, math.sin, math.pi, 2.0 * math.pi
    turned = dx = dy = -0.0
    poses = []
    after = theta
    for v, w in zip(v_mps, w_radps):
        d, turn = v * dt_s, w * dt_s
        turned += turn
        after = theta + turned
        mid = (after - turn) + 0.5 * turn  # the arc's mean heading
        half = pi * (turn / two_pi) or _EPS  # np.sinc's argument, never 0
        shrink = sin(half) / half  # sinc(dtheta / 2): the chord over the arc
        dx += d * (cos(mid) * shrink)
        dy += d * (sin(mid) * shrink)
        if every:
            poses.append((x + dx, y + dy, pi - (pi - after) % two_pi))
    return poses if every else (x + dx, y + dy, pi - (pi - after) % two_pi)


def _sum(values: list[float]) -> float:
    """``float(np.sum(values))`` of a list of floats, bit for bit: numpy's pairwise sum, which
    for up to 128 values adds them into eight partial sums (below eight, in turn)."""
    n = len(values)
    if n < 8:
        total = -0.0
        for value in values:
            total += value
        return total
    if n > 128:
        return float(np.sum(values))
    r0, r1, r2, r3, r4, r5, r6, r7 = values[:8]
    for i in range(8, n - n % 8, 8):
        a0, a1, a2, a3, a4, a5, a6, a7 = values[i : i + 8]
        r0, r1, r2, r3, r4, r5, r6, r7 = r0 + a0, r1 + a1, r2 + a2, r3 + a3, r4 + a4, r5 + a5, r6 + a6, r7 + a7
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for value in values[n - n % 8 :]:
        total += value
    return total


class _Normals:
    """Standard normals of ``rng`` in the order it draws them, taken a few at a time: drawn
    ``block`` at once (a Generator draws the same numbers in blocks as one at a time)."""

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self._rng, self._block = rng, block
        self._values: list[float] = []
        self._next = 0

    def take(self, n: int) -> list[float]:
        """The next ``n`` normals."""
        if self._next + n > len(self._values):
            self._values = self._values[self._next :] + self._rng.standard_normal(max(self._block, n)).tolist()
            self._next = 0
        start, self._next = self._next, self._next + n
        return self._values[start : self._next]


class _ClearanceGrid:
    """Bounds on the clearance of every point of a world, one pair per cell of a square grid.

    The clearance (``footprint.clearance_m``) is a distance, so it changes no faster than the
    point: every point of a cell with centre c and half diagonal r has a clearance between
    clearance(c) - r and clearance(c) + r. The grid covers the world's bounds; points outside
    it get -inf and +inf (no bound). Computed once per world, in one call for all centres.
    """

    def __init__(self, world: World):
        x_min, y_min, x_max, y_max = world.bounds
        n_shapes = max(1, len(world.segments) + len(world.circle_array))
        cell_m = max(_GRID_CELL_M, math.sqrt((x_max - x_min) * (y_max - y_min) * n_shapes / _GRID_MAX_PAIRS))
        self._x_min, self._y_min, self._cell_m = x_min, y_min, cell_m
        self._nx, self._ny = math.floor((x_max - x_min) / cell_m) + 1, math.floor((y_max - y_min) / cell_m) + 1
        centres_x = x_min + (np.arange(self._nx) + 0.5) * cell_m
        centres_y = y_min + (np.arange(self._ny) + 0.5) * cell_m
        centres = np.stack(np.meshgrid(centres_x, centres_y), axis=-1)  # (ny, nx, 2)
        half_diagonal_m = cell_m / math.sqrt(2.0)
        centre_clearance_m = distance_to_shapes_m(centres, world.segments, world.circle_array)
        self._rows = (centre_clearance_m - half_diagonal_m).tolist()
        self._upper_rows = (centre_clearance_m + half_diagonal_m).tolist()

    def _cell(self, x: float, y: float) -> tuple[int, int] | None:
        """(row j, column i) of the cell holding the point (x, y), None outside the grid."""
        i, j = math.floor((x - self._x_min) / self._cell_m), math.floor((y - self._y_min) / self._cell_m)
        return (j, i) if 0 <= i < self._nx and 0 <= j < self._ny else None

    def lower_bound_m(self, x: float, y: float) -> float:
        """A lower bound [m] on the clearance of the point (x, y), -inf outside the grid."""
        cell = self._cell(x, y)
        return -math.inf if cell is None else self._rows[cell[0]][cell[1]]

    def upper_bound_m(self, x: float, y: float) -> float:
        """An upper bound [m] on the clearance of the point (x, y), +inf outside the grid."""
        cell = self._cell(x, y)
        return math.inf if cell is None else self._upper_rows[cell[0]][cell[1]]


class SimRobot(Robot):
    """A simulated Burger in ``world``.

    world: a shipped world's name ("empty", "square", "parking"), a path to a .toml file, or a World
    start: pose [x, y, theta] or a goal/bay name of the world; default: the world's start
    seed: seeds the robot's own random generators (None: fresh entropy, not repeatable)
    noise: True (realistic defaults), False (perfect robot) or a SimNoise
    limits: the velocity envelope (default: the report's 0.16 m/s, 2.5 rad/s)
    lidar: "lds01" (the default: 360 beams, 0.12-3.5 m, 5 Hz, invalid 0.0), "lds02" (240-260 beams
        a revolution, 0.16-8.0 m, 5-6 Hz, invalid NaN) or a turtlelab.LidarSpec
    """

    def __init__(
        self,
        world: str | World = "empty",
        *,
        start=None,
        seed: int | None = None,
        noise: bool | SimNoise = True,
        limits: Limits = LAB_LIMITS,
        lidar: str | LidarSpec = "lds01",
    ):
        super().__init__(limits)
        self.world = world if isinstance(world, World) else load_world(world)
        self.noise = SimNoise.coerce(noise)
        self.spec: RobotSpec = BURGER
        self.lidar: LidarSpec = lidar_named(lidar)
        self._start = self._resolve_start(start)
        self._clearance_grid = None  # (world, its _ClearanceGrid), made when the broad phase first needs it
        self.reset(seed=seed)

    # ----- simulator extras ----------------------------------------------------------------
    def reset(self, start=None, *, seed: int | None = None) -> None:
        """Simulator only: back to ``start`` (default: the start given at creation) at t = 0.

        A given ``seed`` restarts the random generators, so a run repeats bit for bit.
        The robot's calibration errors are drawn anew from the seed.
        """
        if start is not None:
            self._start = self._resolve_start(start)
        if seed is not None or not hasattr(self, "_seed"):
            # without a seed, draw one once: reset() then still repeats this robot's run
            self._seed = seed if seed is not None else np.random.SeedSequence().entropy
        # spawn's first children do not depend on how many are spawned: adding the fourth kept the others' numbers
        motion_seed, imu_seed, lidar_seed, revolution_seed = np.random.SeedSequence(self._seed).spawn(4)
        self._rng_motion = np.random.default_rng(motion_seed)
        self._rng_imu = np.random.default_rng(imu_seed)
        self._rng_lidar = np.random.default_rng(lidar_seed)
        # the revolutions' beams and timing: their own generator, so looking at a scan never changes them
        self._revolutions = RevolutionSource(self.lidar, np.random.default_rng(revolution_seed))
        self._scan_revolution = self._revolutions.next()  # the geometry of the scan at the start
        self._revolution = self._revolutions.next()  # the revolution under way
        self._next_revolution_s = self._revolution.period_s

        n = self.noise
        draw = self._rng_motion.normal
        self._radius_scale = 1.0 + draw(0.0, n.wheel_radius_error, size=2)  # (left, right), true / nominal
        self._half_track_true_m = self.spec.half_track_m * (1.0 + draw(0.0, n.half_track_error))
        self._gyro_bias_radps = float(draw(0.0, n.gyro_bias_radps))
        self._radius_left, self._radius_right = self._radius_scale.tolist()
        # each step's wheel slip (left, right) and gyro noise: standard normals read in order, drawn in blocks
        self._slip_normals = _Normals(self._rng_motion)
        self._gyro_normals = _Normals(self._rng_imu)

        self._t = 0.0
        self._command = (0.0, 0.0)
        self._last_command = (0.0, 0.0)
        self._events.clear()
        self._place(self._start)

    def place(self, pose) -> None:
        """Simulator only: put the robot at ``pose`` (ground truth and odometry), stopped."""
        self._place(self._resolve_start(pose))

    def true_pose(self) -> np.ndarray:
        """Simulator only (None on a robot): the ground-truth pose [x, y, theta] in the world."""
        return self._pose_true.copy()

    @property
    def scan_revolution(self) -> Revolution:
        """Simulator only: the beams and period of the revolution ``scan()`` returns."""
        return self._scan_revolution

    @property
    def next_revolution_s(self) -> float:
        """Simulator only: when the revolution under way ends and a new scan comes [s, robot time]."""
        return self._next_revolution_s

    # ----- the contract --------------------------------------------------------------------
    def time(self) -> float:
        return self._t

    def odometry(self) -> Odometry:
        self._check_open()
        return Odometry(self._t, self._pose_odom, *self._encoder_twist)  # Odometry keeps a copy of its own

    def imu(self) -> Imu:
        self._check_open()
        # the gyro's sample of the last internal step: reading it draws nothing, changes nothing
        return Imu(self._t, wrap_angle(self._settled_imu_yaw()), self._gyro_radps)

    def scan(self) -> Scan:
        self._check_open()
        if self._scan is None:
            self._scan = self._cast_scan(self._scan_pose, self._scan_stamp)
        return self._scan

    def peek_scan(self) -> Scan:
        """The scan ``scan()`` returns now, cast without drawing from the robot's generators.

        The LiDAR noise is drawn from a copy of the generator's state, so a later ``scan()``
        of the same revolution returns the very same ranges, and later revolutions the same
        noise as if nobody had looked: a live view does not change the run it shows.
        """
        self._check_open()
        if self._scan is not None:
            return self._scan
        state = self._rng_lidar.bit_generator.state
        try:
            return self._cast_scan(self._scan_pose, self._scan_stamp)
        finally:
            self._rng_lidar.bit_generator.state = state

    def _send_command(self, v_mps: float, w_radps: float) -> None:
        self._command = (v_mps, w_radps)

    def _advance(self, dt_s: float) -> None:
        n_steps = max(1, round(dt_s / SUBSTEP_S))
        h = dt_s / n_steps
        t_start = self._t
        noise = self.noise
        v_cmd, w_cmd = self._command

        # 1. encoders: the wheels track their setpoints
        v_left_enc, v_right_enc = unicycle_to_wheels(v_cmd, w_cmd, self.spec.half_track_m)
        v_enc = 0.5 * (v_left_enc + v_right_enc)
        # 2. the floor: true radius and slip, (left, right) per step; plain floats, numpy's operations
        #    in numpy's order (normal(0, s) is 0 + s z), so the bits are the ones the arrays gave
        slip_sigma = noise.wheel_slip * math.sqrt(SUBSTEP_S / h)
        z = self._slip_normals.take(2 * n_steps)
        left, right = v_left_enc * self._radius_left, v_right_enc * self._radius_right
        two_track = 2.0 * self._half_track_true_m
        v_true, w_true = [], []
        for k in range(0, 2 * n_steps, 2):
            v_left, v_right = (1.0 + (0.0 + slip_sigma * z[k])) * left, (1.0 + (0.0 + slip_sigma * z[k + 1])) * right
            v_true.append(0.5 * (v_right + v_left))
            w_true.append((v_right - v_left) / two_track)
        # 3. the gyro reads w + bias + white noise (its own generator: drawn before the contact test, the same numbers)
        gyro_sigma = noise.gyro_noise_density_radps_rthz / math.sqrt(h)
        gyro_normals = self._gyro_normals.take(n_steps)

        poses = _arcs(self._pose_true.tolist(), v_true, w_true, h)
        blocked_at = self._first_contact(poses, v_true, w_true, h)
        self._clearance_moved(sum(map(abs, v_true)) * h, self._reach_m(v_true, w_true, h))
        if blocked_at is not None:
            k, contact_pose = blocked_at
            contact = tuple(float(c) for c in contact_pose)
            poses[k:] = [contact] * (n_steps - k)
            w_true[k:] = [0.0] * (n_steps - k)
            if not self._in_contact:
                self._record_event("collision", pose=list(contact), command=[v_cmd, w_cmd])
            self._in_contact = True
        else:
            self._in_contact = False
        bias = self._gyro_bias_radps
        gyro = [(w + bias) + (0.0 + gyro_sigma * g) for w, g in zip(w_true, gyro_normals)]

        # 4. odometry: encoder distance along the IMU heading
        odom = _arcs(self._pose_odom.tolist(), [v_enc] * n_steps, gyro, h, every=False)  # its last pose is all anyone reads

        self._t = t_start + dt_s
        self._pose_true = np.array(poses[-1])
        self._pose_odom = np.array(odom)
        self._gyro_radps = gyro[-1]
        self._gyro_owed.append((gyro, h))  # added to the IMU's yaw when it is read
        if len(self._gyro_owed) >= _GYRO_OWED_MAX:
            self._settled_imu_yaw()
        self._encoder_twist = (v_enc, (v_right_enc - v_left_enc) / (2.0 * self.spec.half_track_m))

        # the LiDAR: every revolution that ended in (t_start, t]; the latest one is the scan
        while self._next_revolution_s <= self._t + 1e-9 * self._revolution.period_s:
            end_s, ended = self._next_revolution_s, self._revolution
            k = min(n_steps - 1, max(0, round((end_s - t_start) / h) - 1))
            self._scan_pose, self._scan_stamp, self._scan_revolution, self._scan = np.array(poses[k]), end_s, ended, None
            self._revolution = self._revolutions.next()
            if self._revolutions.steady:  # on a grid of whole periods, as a steady LiDAR turns: no drift over a long run
                self._next_revolution_s = (round(end_s / ended.period_s) + 1) * ended.period_s
            else:
                self._next_revolution_s = end_s + self._revolution.period_s

    # ----- internals -------------------------------------------------------------------------
    def _resolve_start(self, start) -> np.ndarray:
        """A free start pose, heading wrapped to (-pi, pi], from a pose or a goal/bay name."""
        if start is None or isinstance(start, str):
            start = self.world.pose_of(start)
        pose = pose_array("start", start)
        pose[2] = wrap_angle(pose[2])
        problem = self.world.placement_problem(pose, self.spec)
        if problem is not None:
            raise ConfigError(f"start {pose.tolist()} {problem} of world {self.world.name!r}")
        return pose

    def _place(self, pose: np.ndarray) -> None:
        self._pose_true = pose.copy()
        self._pose_odom = pose.copy()
        self._imu_yaw = float(pose[2])
        self._gyro_owed = []  # (a sleep's gyro readings [rad/s], its internal step [s]) not yet in the IMU's yaw
        self._gyro_radps = self._gyro_bias_radps  # standing still, the gyro reads its bias
        self._encoder_twist = (0.0, 0.0)
        self._command = (0.0, 0.0)
        self._scan_pose, self._scan_stamp, self._scan = pose.copy(), self._t, None
        self._clearance_known = None  # (world, lower bound [m] on the clearance of the true position)
        self._footprint_gap_known = None  # (world, lower bound [m] on the footprint's gap at the true pose)
        self._ranges_cache = None  # (world, its WorldRays, beam angles, last pose cast (a list), its ranges)
        self._in_contact = False  # placed on free floor: the next contact is a new collision

    def _first_contact(self, poses, v_true, w_true, h):
        """(k, pose) of the first internal step whose arc would touch anything, or None.

        ``poses``: the (x, y, theta) after each step; ``v_true``, ``w_true``: each step's speeds (floats).

        Contact is continuous: every pose along every arc counts, not only the ends of the
        10 ms steps, so no speed carries the footprint through a wall.

        Broad phase: no footprint point moves further than |v| h + R |w| h in a step (R the
        footprint's bounding radius), so with more clearance than that, nothing is checked;
        nor when the footprint's own gap to the world (``footprint_clearance_m``) is larger than
        the sum of those steps.

        Swept phase: any pose on the arc of step k is within d_k / 2 of one of its ends
        (d_k = |v_k| h + R |w_k| h), so when the footprint at both ends, grown by d_k / 2
        on every side, touches nothing, neither does any pose in between. All ends are
        tested at once; only a step with an end that near a shape is searched exactly
        (``_sweep_step``).
        """
        radius = self.spec.bounding_radius_m
        if not self._in_contact:
            reach_m = self._reach_m(v_true, w_true, h)  # the sum of the d_k: no footprint point moves further
            if self._clear_by_more_than(radius + reach_m) or self._footprint_clear_by_more_than(reach_m):
                return None
        reach_m = [abs(v) * h + radius * abs(w) * h for v, w in zip(v_true, w_true)]  # d_k [m]
        reach, v_true, w_true = np.array(reach_m), np.asarray(v_true), np.asarray(w_true)
        ends = np.concatenate([self._pose_true[None, :], np.asarray(poses)])  # step k runs from ends[k] to ends[k + 1]
        margin = 0.5 * np.maximum(np.append(reach, 0.0), np.insert(reach, 0, 0.0))  # each end: half its steps' larger reach
        near = footprints_touch(self.world, ends, self.spec, margin)
        gaps: dict[int, float] = {}  # exact footprint clearance of ends[i], computed when needed

        def gap(i: int) -> float:
            if i not in gaps:
                gaps[i] = footprint_clearance_m(self.world, ends[i], self.spec)
            return gaps[i]

        for k in np.flatnonzero(near[:-1] | near[1:]):
            free_fraction = self._sweep_step(ends[k], v_true[k], w_true[k], h, gap(k), gap(k + 1))
            if free_fraction is not None:
                return int(k), integrate_pose(ends[k], v_true[k], w_true[k], free_fraction * h)
        return None

    def _sweep_step(self, start_pose, v, w, h, gap_start_m, gap_end_m) -> float | None:
        """The fraction of the step at the last free pose before the first contact along its arc, or None.

        The footprint clearance changes no faster than a footprint point moves, at most
        s = |v| + R |w|. So an interval [lo, hi] of the step whose ends have clearances
        g_lo, g_hi holds no contact when  g_lo + g_hi > s (hi - lo) h.  Otherwise it is
        halved, earlier half first, until a contact is bracketed to 2^-16 of the step
        (halving towards a touching end is plain bisection, so a simple contact is found
        exactly where bisection finds it), or until the interval is too short for any
        point to move more than ``_SWEEP_TOLERANCE_M``.
        """
        speed = abs(v) + self.spec.bounding_radius_m * abs(w)

        def gap(fraction: float) -> float:
            return footprint_clearance_m(self.world, integrate_pose(start_pose, v, w, fraction * h), self.spec)

        def first_contact(lo, gap_lo, hi, gap_hi, depth) -> float | None:
            reach_m = speed * (hi - lo) * h
            if gap_hi > 0.0 and (gap_lo + gap_hi > reach_m or reach_m <= _SWEEP_TOLERANCE_M):
                return None  # free all the way
            if depth == _BISECTION_STEPS:
                return lo if gap_hi == 0.0 else None
            mid = 0.5 * (lo + hi)
            gap_mid = gap(mid)
            found = first_contact(lo, gap_lo, mid, gap_mid, depth + 1)
            if found is None and gap_mid > 0.0:
                found = first_contact(mid, gap_mid, hi, gap_hi, depth + 1)
            return found

        return first_contact(0.0, gap_start_m, 1.0, gap_end_m, 0)

    def _settled_imu_yaw(self) -> float:
        """The IMU's yaw [rad], the integral of the gyro: each sleep adds sum(g_k h) of its steps (numpy's
        pairwise sum, ``_sum``), in turn; added up when read, as a run that never reads it need not."""
        for gyro, h in self._gyro_owed:
            self._imu_yaw += _sum([g * h for g in gyro])
        self._gyro_owed.clear()
        return self._imu_yaw

    def _clear_by_more_than(self, margin_m: float) -> bool:
        """``clearance_m(world, true position) > margin_m``, computed only when a remembered bound falls short.

        The clearance is a distance, so it changes no faster than the position: after the
        robot drove arcs of total length s, it is at least the last computed value minus s
        (``_clearance_moved``). When that bound beats the margin, the answer is True without
        looking; otherwise the world's clearance grid is asked for a bound, and when that falls
        short too and the grid's upper bound does not settle it (below the margin: False), the
        clearance is computed afresh: the answer is exactly the one the fresh value gives.
        """
        known = self._clearance_known
        if known is not None and known[0] is self.world and known[1] > margin_m + _BOUND_SLACK_M:
            return True
        if self._clearance_grid is None or self._clearance_grid[0] is not self.world:
            self._clearance_grid = (self.world, _ClearanceGrid(self.world))
        x, y = self._pose_true[:2].tolist()
        bound = self._clearance_grid[1].lower_bound_m(x, y)
        if bound > margin_m + _BOUND_SLACK_M:
            self._clearance_known = (self.world, bound)
            return True
        if self._clearance_grid[1].upper_bound_m(x, y) < margin_m - _BOUND_SLACK_M:
            return False  # the clearance falls short of the margin for certain: nothing to compute
        clearance = clearance_m(self.world, self._pose_true[:2])
        self._clearance_known = (self.world, clearance)
        return clearance > margin_m

    def _footprint_clear_by_more_than(self, reach_m: float) -> bool:
        """``footprint_clearance_m(world, true pose) > reach_m``, computed only when a remembered bound falls short.

        As with the clearance (``_clear_by_more_than``): the footprint's gap changes no faster
        than its points move, so after steps that moved no point further than their reach s
        in total, it is at least the last computed gap minus s (``_clearance_moved``).
        """
        known = self._footprint_gap_known
        if known is not None and known[0] is self.world and known[1] > reach_m + _BOUND_SLACK_M:
            return True
        gap_m = footprint_clearance_m(self.world, self._pose_true, self.spec)
        self._footprint_gap_known = (self.world, gap_m)
        return gap_m > reach_m

    def _reach_m(self, v_true, w_true, h: float) -> float:
        """How far any footprint point can move in the steps at speeds ``v_true``, ``w_true`` (floats) of ``h`` each:
        sum_k (|v_k| + R |w_k|) h, R the footprint's bounding radius [m]."""
        return h * (sum(map(abs, v_true)) + self.spec.bounding_radius_m * sum(map(abs, w_true)))

    def _clearance_moved(self, distance_m: float, reach_m: float) -> None:
        """The true position moved along arcs of total length ``distance_m`` and no footprint point
        further than ``reach_m``: lower the bounds."""
        if self._clearance_known is not None:
            world, bound = self._clearance_known
            self._clearance_known = (world, bound - distance_m)
        if self._footprint_gap_known is not None:
            world, bound = self._footprint_gap_known
            self._footprint_gap_known = (world, bound - reach_m)

    def _true_ranges(self, pose: np.ndarray, revolution: Revolution) -> np.ndarray:
        """The exact range [m] of every beam of ``revolution`` from ``pose`` (+inf: no hit), cast again only when the pose, beams or world changed.

        What depends on the world alone (its shapes as ray-casting columns) is computed once,
        the beam angles once per revolution geometry (once for a steady LiDAR); a robot standing
        still sees the same ranges again (its noise is drawn anew in ``_cast_scan``).
        """
        cache = self._ranges_cache
        if cache is None or cache[0] is not self.world:
            cache = (self.world, WorldRays(self.world.segments, self.world.circle_array), None, None, None)
        world, rays, beams, last_pose, last_ranges = cache
        if beams is None or beams[0] != revolution[:3]:
            beams, last_pose = (revolution[:3], revolution.beam_angles_rad), None
        beam_angles_rad = beams[1]
        pose_WR = pose.tolist()
        if last_pose == pose_WR:
            return last_ranges
        origin_W = robot_to_world(self.spec.lidar_offset_R, pose_WR)  # the sensor's origin in the world
        true_m = rays(origin_W, pose_WR[2] + beam_angles_rad)
        true_m.setflags(write=False)
        self._ranges_cache = (world, rays, beams, pose_WR, true_m)
        return true_m

    def _cast_scan(self, pose: np.ndarray, stamp_s: float) -> Scan:
        lidar, noise, revolution = self.lidar, self.noise, self._scan_revolution
        true_m = self._true_ranges(pose, revolution)
        # a beam returns (``returned``) when its true range lies in the window, its noisy range is
        # not below the minimum and it does not drop out; every other beam reads the invalid value
        returned = (true_m >= lidar.range_min_m) & (true_m <= lidar.range_max_m)
        ranges = true_m
        if noise.lidar_range > 0.0:
            sigma = noise.lidar_range * lidar.range_sigma_m(np.where(returned, true_m, 0.0))
            ranges = true_m + self._rng_lidar.normal(0.0, 1.0, true_m.size) * sigma
            returned &= ranges >= lidar.range_min_m
        if noise.lidar_dropout > 0.0:
            returned &= self._rng_lidar.random(true_m.size) >= noise.lidar_dropout
        ranges = np.where(returned, ranges, lidar.invalid_value)
        return Scan(
            ranges,
            revolution.angle_min_rad,
            revolution.angle_increment_rad,
            lidar.range_min_m,
            lidar.range_max_m,
            stamp_s,
            self.spec.lidar_offset_R,
        )

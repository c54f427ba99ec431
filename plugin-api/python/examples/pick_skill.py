"""The built-in ``pick`` skill (``skills/src/pick.rs``) ported to Python, standard library only.

The grasp is planned from the object's box and its support: top-down (pitch -pi/2, grasp point
just above the object's top) when the support's clearance leaves room for the hand above the
object (and the object still hangs high enough with the arm at rest), otherwise horizontal from
the robot's side. A pre-grasp point 0.12 m back along the approach comes first. When no grasp is
reachable from the current base pose, the base turns to face the object and drives along the
line to it (at most 0.6 m, watching the lidar) before a less preferred approach is tried. The
arm moves in straight Cartesian segments (analytic IK of the 5-DOF arm every tick): to the
pre-grasp height next to the body, to the pre-grasp, slowly onto the grasp point; then the
gripper closes, the hold is checked, one closer re-grasp is tried, and the object is lifted
0.15 m (out of a container: a little up, back out horizontally, then up).

Run: ``python3 pick_skill.py [--framing lines|length]`` (homie starts it for you).
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from homie_plugin import command, run_skill  # noqa: E402

PI, HALF_PI, INF = math.pi, math.pi / 2.0, float("inf")
DT = 1.0 / 30.0                # control period (CONTROL_HZ = 30)
PRE_GRASP = 0.12               # pre-grasp distance back along the approach, m
GRASP_GAP = 0.02               # gap between grasp point and object surface, m
LIFT = 0.15                    # lift height, m
TOP_DOWN_CLEARANCE = 0.32      # free height above the object needed for top-down, m
MAX_SHIFT = 0.6                # largest base shift for reaching, m
LIFTED = 0.05                  # rise of the object's bottom the host counts as lifted, m
REST_MARGIN = 0.015            # margin of the lift at rest above LIFTED, m
EPS, LIFT_STEP = 1e-9, 0.01    # IK tolerance and lift search spacing
STALL_TICKS, PITCH_RATE = 150, 1.0  # arm motion: stall limit (ticks), reference pitch rate


# --- small geometry -------------------------------------------------------------------------

def finite(*values):
    """Whether every value is a finite number (JSON ``null`` from a NaN is not)."""
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in values)


def clamp(v, lo, hi):
    """``v`` limited to ``[lo, hi]``."""
    return lo if v < lo else hi if v > hi else v


def wrap_angle(a):
    """Wraps an angle into ``(-pi, pi]``."""
    if not math.isfinite(a):
        return a
    r = a % (2.0 * PI)
    return r - 2.0 * PI if r > PI else r


def move_toward(current, target, max_step):
    """Moves ``current`` towards ``target`` by at most ``max_step``."""
    d = target - current
    return target if abs(d) <= max_step else current + math.copysign(max_step, d)


def dist2(a, b):
    """Planar distance."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


def dist3(a, b):
    """Distance in space."""
    dx, dy, dz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def normalize2(v):
    """Unit planar vector along ``v``, or ``None`` when (nearly) zero or not finite."""
    n = math.hypot(v[0], v[1])
    return (v[0] / n, v[1] / n) if math.isfinite(n) and n > 1e-9 else None


def to_box_frame(center, yaw, p):
    """World point ``p`` in the frame of a planar box."""
    s, c = math.sin(yaw), math.cos(yaw)
    dx, dy = p[0] - center[0], p[1] - center[1]
    return (c * dx + s * dy, -s * dx + c * dy)


def box_support(yaw, half, d):
    """Half-width of an oriented rectangle along unit direction ``d``."""
    s, c = math.sin(yaw), math.cos(yaw)
    return abs(d[0] * c + d[1] * s) * half[0] + abs(-d[0] * s + d[1] * c) * half[1]


def base_to_world(base, p):
    """A base-frame point in the world, for planar base pose ``[x, y, yaw]``."""
    s, c = math.sin(base[2]), math.cos(base[2])
    return (base[0] + c * p[0] - s * p[1], base[1] + s * p[0] + c * p[1], p[2])


def world_to_base(base, p):
    """A world point in the base frame of planar pose ``[x, y, yaw]``."""
    s, c = math.sin(base[2]), math.cos(base[2])
    dx, dy = p[0] - base[0], p[1] - base[1]
    return (c * dx + s * dy, -s * dx + c * dy, p[2])


def turn_rate(err, max_rate):
    """Turning rate towards heading error ``err``, at least 0.15 rad/s so the base does not creep."""
    w = clamp(2.5 * err, -max_rate, max_rate)
    return math.copysign(0.15, err) if abs(w) < 0.15 and abs(err) > 1e-3 else w


def min_range_in_sector(lidar, center, half_width):
    """Shortest lidar range within ``half_width`` of bearing ``center`` (relative to the heading)."""
    best = lidar.get("max_range")
    best = best if finite(best) else INF
    a0, inc = lidar.get("angle_min"), lidar.get("angle_increment")
    if not finite(a0, inc):
        return best
    for i, r in enumerate(lidar.get("ranges") or []):
        if finite(r) and r >= 0.0 and r < best and abs(wrap_angle(a0 + i * inc - center)) <= half_width:
            best = r
    return best


# --- kinematics (plugin-api/src/kinematics.rs) and analytic IK (skills/src/ik.rs) ------------

class Arm:
    """The arm of a serde ``RobotSpec``: torso lift, shoulder yaw, three pitch joints."""

    def __init__(self, spec):
        self.shoulder = tuple(spec["shoulder"])
        self.links = tuple(spec["links"])
        self.lower = tuple(l["lower"] for l in spec["limits"])
        self.upper = tuple(l["upper"] for l in spec["limits"])
        self.max_velocity = tuple(l["max_velocity"] for l in spec["limits"])
        self.rest = tuple(spec["rest"])

    def forward(self, q):
        """Grasp point in the base frame for joints ``q`` (forward kinematics)."""
        sy, cy = math.sin(q[1]), math.cos(q[1])
        p = [self.shoulder[0], self.shoulder[1], self.shoulder[2] + q[0]]
        pitch = 0.0
        for i, length in enumerate(self.links):
            pitch += q[2 + i]
            cp, sp = math.cos(pitch), math.sin(pitch)
            p = [p[0] + cp * cy * length, p[1] + cp * sy * length, p[2] + sp * length]
        return tuple(p)


def _within(v, lo, hi):
    return lo - EPS <= v <= hi + EPS


def _closest_in_limits(a, lo, hi):
    """The representative of angle ``a`` (mod 2 pi) nearest the limit interval."""
    x = (0.5 * (lo + hi) - a) / (2.0 * PI)
    k = math.copysign(math.floor(abs(x) + 0.5), x)  # Rust's round(): half away from zero
    return a + k * 2.0 * PI


def solve_at_lift(arm, p, pitch, lift):
    """IK solutions at a fixed torso lift: forward before back over the shoulder, elbow-up
    (``q3 <= 0``) before elbow-down; only solutions within the joint limits."""
    out = []
    if not (finite(*p) and finite(pitch, lift)):
        return out
    lo, hi = arm.lower, arm.upper
    if lift < lo[0] - EPS or lift > hi[0] + EPS:
        return out
    l1, l2, l3 = arm.links
    sh_z = arm.shoulder[2] + lift
    dx, dy = p[0] - arm.shoulder[0], p[1] - arm.shoulder[1]
    r = math.hypot(dx, dy)
    yaw = 0.0 if r < 1e-9 else math.atan2(dy, dx)
    flipped = yaw - PI if yaw > 0.0 else yaw + PI
    sp, cp = math.sin(pitch), math.cos(pitch)
    for yaw_, radial in ((yaw, r), (flipped, -r)):
        if not _within(yaw_, lo[1], hi[1]) or (radial < 0.0 and r < 1e-9):
            continue
        wr = radial - l3 * cp
        wz = p[2] - sh_z - l3 * sp
        c3 = (wr * wr + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if math.isnan(c3) or abs(c3) > 1.0 + EPS:
            continue
        base_q3 = math.acos(clamp(c3, -1.0, 1.0))
        for sign in (-1.0, 1.0):
            if sign > 0.0 and base_q3 < 1e-12:
                break  # both branches coincide
            q3 = sign * base_q3
            q2 = math.atan2(wz, wr) - math.atan2(l2 * math.sin(q3), l1 + l2 * math.cos(q3))
            q2 = _closest_in_limits(q2, lo[2], hi[2])
            q4 = _closest_in_limits(pitch - q2 - q3, lo[4], hi[4])
            q = (clamp(lift, lo[0], hi[0]), yaw_, q2, q3, q4)
            if all(_within(v, a, b) for v, a, b in zip(q, lo, hi)):
                out.append(q)
    return out


def natural_lift(arm, p, pitch):
    """The lift putting the shoulder at the wrist's height, clamped into the lift's limits."""
    lift = p[2] - arm.links[2] * math.sin(pitch) - arm.shoulder[2]
    return clamp(lift, arm.lower[0], arm.upper[0]) if math.isfinite(lift) else arm.lower[0]


def lift_candidates(arm, p, pitch, preferred=None):
    """Lifts to try, nearest the preferred one first, 1 cm apart, both limits included."""
    lo, hi = arm.lower[0], arm.upper[0]
    pref = preferred if preferred is not None and math.isfinite(preferred) else natural_lift(arm, p, pitch)
    pref = clamp(pref, lo, hi)
    steps = int(math.ceil(max(hi - lo, 0.0) / LIFT_STEP)) + 1
    lifts = [pref]
    for k in range(1, steps + 1):
        d = k * LIFT_STEP
        for l in (pref - d, pref + d):
            if lo - EPS <= l <= hi + EPS:
                lifts.append(clamp(l, lo, hi))
    return lifts + [lo, hi]


def solve(arm, p, pitch, preferred_lift=None):
    """Joints putting the grasp point at base-frame ``p`` with total pitch ``pitch``
    (``q2 + q3 + q4``), searching the lift outward from the preferred one; ``None`` if unreachable."""
    if not (finite(*p) and finite(pitch)):
        return None
    for lift in lift_candidates(arm, p, pitch, preferred_lift):
        sols = solve_at_lift(arm, p, pitch, lift)
        if sols:
            return sols[0]
    return None


def joint_distance(a, b):
    """Largest absolute joint difference."""
    return max(abs(x - y) for x, y in zip(a, b))


def solve_near(arm, p, pitch, lift, q_prev):
    """Like :func:`solve` from lift ``lift``, picking the solution nearest ``q_prev``."""
    if not (finite(*p) and finite(pitch)):
        return None
    for l in lift_candidates(arm, p, pitch, lift):
        sols = solve_at_lift(arm, p, pitch, l)
        if sols:
            return min(sols, key=lambda s: joint_distance(s, q_prev))
    return None


# --- Cartesian arm motion (skills/src/motion.rs) ---------------------------------------------

class ArmMotion:
    """The grasp point follows straight segments through world waypoints ``(point, pitch,
    speed)``; the reference advances only while the arm keeps up. ``step`` returns
    ``("moving", q)``, ``("arrived", q)``, ``("unreachable", None)`` or ``("stalled", None)``."""

    def __init__(self, grasp_point, q, waypoints):
        self.waypoints = [[tuple(p), pitch, speed] for p, pitch, speed in waypoints]
        self.reference = tuple(grasp_point)
        self.ref_pitch = q[2] + q[3] + q[4]
        self.seg_lift = None
        self.lift = q[0]
        self.last_q = tuple(q)
        self.tolerance, self.lag_limit = 0.012, 0.04
        self.waiting = 0
        self.jumping = False

    def retarget_last(self, point):
        """Moves the last waypoint."""
        if self.waypoints:
            self.waypoints[-1][0] = tuple(point)

    def remaining(self):
        """Waypoints still ahead."""
        return len(self.waypoints)

    def step(self, arm, base, q, grasp):
        """One tick with the base pose, measured joints and grasp point (world)."""
        if not self.waypoints:
            s = solve_near(arm, world_to_base(base, self.reference), self.ref_pitch, self.lift,
                           self.last_q)
            if s is None:
                return ("unreachable", None)
            self.last_q = s
            return ("arrived", s)
        point, pitch, speed = self.waypoints[0]
        target_local = world_to_base(base, point)
        if self.seg_lift is None:
            s = solve(arm, target_local, pitch)
            self.seg_lift = None if s is None else s[0]
            if self.seg_lift is None and len(self.waypoints) > 1:
                self.waypoints.pop(0)  # an unreachable via point is skipped
                return self.step(arm, base, q, grasp)
        if self.jumping:  # joint-space move straight to the segment's end
            lift = q[0] if self.seg_lift is None else self.seg_lift
            s = solve_near(arm, target_local, pitch, lift, q)
            if s is None:
                return ("unreachable", None)
            self.last_q, self.lift = s, s[0]
            if dist3(grasp, point) <= self.tolerance and joint_distance(q, s) < 0.02:
                self.jumping = False
                self.reference, self.ref_pitch = point, pitch
                return self._finish_segment(s)
            self.waiting += 1
            if self.waiting > 2 * STALL_TICKS:
                return ("stalled", None)
            return ("moving", s)
        if dist3(grasp, self.reference) <= self.lag_limit:
            left = dist3(self.reference, point)
            pitch_left = abs(pitch - self.ref_pitch)
            frac_pos = min(max(speed, 0.01) * DT / left, 1.0) if left > 1e-9 else 1.0
            frac_pitch = min(PITCH_RATE * DT / pitch_left, 1.0) if pitch_left > 1e-9 else 1.0
            frac = min(frac_pos, frac_pitch)
            self.reference = tuple(r + frac * (t - r) for r, t in zip(self.reference, point))
            self.ref_pitch += frac * (pitch - self.ref_pitch)
            if frac >= 1.0:
                self.reference, self.ref_pitch = point, pitch
        lift_goal = self.lift if self.seg_lift is None else self.seg_lift
        lift_des = move_toward(self.lift, lift_goal, 0.9 * arm.max_velocity[0] * DT)
        local = world_to_base(base, self.reference)
        prev = self.last_q
        sols = solve_at_lift(arm, local, self.ref_pitch, lift_des)
        s = (min(sols, key=lambda x: joint_distance(x, prev)) if sols
             else solve_near(arm, local, self.ref_pitch, lift_des, prev))
        if s is None:
            self.jumping, self.waiting = True, 0
            lift = q[0] if self.seg_lift is None else self.seg_lift
            s = solve_near(arm, target_local, pitch, lift, q)
            if s is None:
                return ("unreachable", None)
            self.last_q = s
            return ("moving", s)
        self.last_q, self.lift = s, s[0]
        at_end = self.reference == point and self.ref_pitch == pitch
        if at_end and dist3(grasp, point) <= self.tolerance and abs(q[0] - s[0]) < 0.01:
            return self._finish_segment(s)
        self.waiting += 1
        if dist3(grasp, self.reference) <= self.lag_limit and not at_end:
            self.waiting = 0
        if self.waiting > STALL_TICKS:
            return ("stalled", None)
        return ("moving", s)

    def _finish_segment(self, s):
        self.waypoints.pop(0)
        self.seg_lift, self.waiting = None, 0
        return ("moving", s) if self.waypoints else ("arrived", s)


# --- clearance grid and base repositioning (skills/src/{grid,reposition}.rs) -----------------

def _edt_1d(f):
    """1-D squared Euclidean distance transform (lower envelope of parabolas)."""
    n = len(f)
    v, z, d = [0] * n, [0.0] * (n + 1), [0.0] * n
    k, z[0] = 0, -INF
    if n:
        z[1] = INF
    for q in range(1, n):
        while True:
            p = v[k]
            s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p))
            if k > 0 and s <= z[k]:
                k -= 1
            else:
                break
        k += 1
        v[k], z[k], z[k + 1] = q, s, INF
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        dq = q - v[k]
        d[q] = dq * dq + f[v[k]]
    return d


class Clearance:
    """Distance from cells of a serde ``OccupancyGrid`` to the nearest obstacle surface
    (exact distance transform; cells outside the grid count as occupied)."""

    def __init__(self, grid):
        res, origin = grid["resolution"], grid["origin"]
        w, h, cells = grid["width"], grid["height"], grid["cells"]
        if not (finite(res) and res > 0 and finite(*origin)) or w <= 0 or h <= 0 \
                or len(cells) != w * h:
            raise ValueError("unusable occupancy grid")
        self.res, self.origin, self.w, self.h = res, tuple(origin), w, h
        self.occupied = [c != 0 for c in cells]
        pw, ph = w + 2, h + 2
        big = float((pw * pw + ph * ph) * 4)
        rows = [[0.0 if (x == 0 or y == 0 or x > w or y > h or self.occupied[(y - 1) * w + x - 1])
                 else big for x in range(pw)] for y in range(ph)]
        cols = [_edt_1d([rows[y][x] for y in range(ph)]) for x in range(pw)]
        rows = [_edt_1d([cols[x][y] for x in range(pw)]) for y in range(ph)]
        self.distance = [math.sqrt(rows[y + 1][x + 1]) * res for y in range(h) for x in range(w)]

    def clearance_at(self, p):
        """Clearance (m) of the cell containing world point ``p``; 0 if occupied or outside."""
        fx = math.floor((p[0] - self.origin[0]) / self.res) if finite(p[0]) else -1
        fy = math.floor((p[1] - self.origin[1]) / self.res) if finite(p[1]) else -1
        if not (0 <= fx < self.w and 0 <= fy < self.h):
            return 0.0
        i = fy * self.w + fx
        return 0.0 if self.occupied[i] else max(self.distance[i] - 0.5 * self.res, 0.0)

    def segment_clearance(self, a, b):
        """Smallest clearance along segment ``a``–``b`` (sampled at a quarter cell)."""
        length = dist2(a, b)
        if not math.isfinite(length):
            return 0.0
        n = int(clamp(math.ceil(length / (0.25 * self.res)), 1, 100000))
        return min(self.clearance_at((a[0] + i / n * (b[0] - a[0]), a[1] + i / n * (b[1] - a[1])))
                   for i in range(n + 1))


def choose_pose(grid, base, origin, poi, max_shift, clearance, feasible):
    """Nearest base pose from which ``feasible(pose)`` holds: the current pose, then facing
    ``poi`` in place, then 2 cm steps along the line to (or away from) ``poi``, facing it, at
    most ``max_shift`` from ``origin``, keeping ``clearance`` along the drive. ``None`` if none."""
    if feasible(base):
        return base
    p = (base[0], base[1])
    u = normalize2((poi[0] - p[0], poi[1] - p[1]))
    if u is None:
        return None
    yaw = math.atan2(u[1], u[0])
    if feasible((p[0], p[1], yaw)):
        return (p[0], p[1], yaw)
    start = INF if grid is None else grid.clearance_at(p)
    path_clearance = min(clearance, start - 0.005)
    for k in range(1, int(math.ceil(max_shift / 0.02)) + 2):
        for s in (k * 0.02, -k * 0.02):
            q = (p[0] + s * u[0], p[1] + s * u[1])
            if dist2(q, origin) > max_shift + 1e-9 or dist2(q, poi) < 0.2:
                continue
            if grid is not None and (grid.clearance_at(q) < clearance
                                     or grid.segment_clearance(p, q) < path_clearance):
                continue
            if feasible((q[0], q[1], yaw)):
                return (q[0], q[1], yaw)
    return None


class BaseMove:
    """Turn towards a pose's position, drive straight to it (stopping for lidar obstacles
    closer than ``base_radius + margin``), then turn to its heading. ``step`` returns
    ``("moving", (v, w))``, ``("arrived", None)`` or ``("blocked", None)``."""

    def __init__(self, goal, base_radius, margin):
        self.goal, self.phase, self.base_radius, self.margin, self.speed = goal, 0, base_radius, margin, 0.25

    def step(self, pose, lidar):
        """One tick from base pose ``pose``."""
        g = self.goal
        d = dist2(pose, g)
        if self.phase == 0:
            if d < 0.01:
                self.phase = 2
            else:  # drive forwards or backwards, whichever needs less turning
                heading = math.atan2(g[1] - pose[1], g[0] - pose[0])
                fwd, back = wrap_angle(heading - pose[2]), wrap_angle(heading + PI - pose[2])
                err = fwd if abs(fwd) <= abs(back) else back
                if abs(err) < 0.02:
                    self.phase = 1
                else:
                    return ("moving", (0.0, turn_rate(err, 1.0)))
        if self.phase == 1:
            hx, hy = math.cos(pose[2]), math.sin(pose[2])
            s = (g[0] - pose[0]) * hx + (g[1] - pose[1]) * hy
            if abs(s) < 0.01 or d < 0.01:
                self.phase = 2
            else:
                v = clamp(1.5 * s, -self.speed, self.speed)
                v = math.copysign(0.03, s) if abs(v) < 0.03 else v
                if min_range_in_sector(lidar, 0.0 if v > 0 else PI, 0.6) < self.base_radius + self.margin:
                    return ("blocked", None)
                lateral = -(g[0] - pose[0]) * hy + (g[1] - pose[1]) * hx
                return ("moving", (v, clamp(3.0 * lateral * math.copysign(1.0, v), -0.3, 0.3)))
        err = wrap_angle(g[2] - pose[2])
        return ("arrived", None) if abs(err) < 0.02 else ("moving", (0.0, turn_rate(err, 1.0)))


# --- grasp planning (skills/src/pick.rs) -----------------------------------------------------

def hang_limit(arm, target, position):
    """How far below the grasp point the object's bottom may hang and still count as lifted
    with the arm at rest."""
    support = target.get("support")
    support_z = support["center"][2] if support else position[2] - target["half_extents"][2]
    return arm.forward(arm.rest)[2] - support_z - LIFTED - REST_MARGIN


def approach_tiers(arm, target):
    """Approaches in tiers of preference: ``[["top"], ["side"]]`` when a top-down approach
    fits above the object, else ``[["side"]]``."""
    h2 = 2.0 * target["half_extents"][2]
    support = target.get("support")
    fits = (support is None or support["clearance"] >= h2 + TOP_DOWN_CLEARANCE) \
        and h2 + GRASP_GAP <= hang_limit(arm, target, target["position"])
    return [["top"], ["side"]] if fits else [["side"]]


def retract_distance(target, position, u):
    """How far to pull the object back along ``-u`` to get it out over its support's edge."""
    half = target["half_extents"]
    r = math.hypot(half[0], half[1])
    s = target.get("support")
    if not s:
        return 0.2
    l = to_box_frame(s["center"], s["yaw"], position)
    sn, cs = math.sin(s["yaw"]), math.cos(s["yaw"])
    d = (-(cs * u[0] + sn * u[1]), -(-sn * u[0] + cs * u[1]))

    def exit_(p, dd, hh):
        return (hh - p) / dd if dd > 1e-9 else (-hh - p) / dd if dd < -1e-9 else INF
    t = min(exit_(l[0], d[0], s["half_size"][0]), exit_(l[1], d[1], s["half_size"][1]))
    return min(max(t, 0.0) + r + 0.15, 0.7)


def plan_grasp_with(arm, target, position, base, allowed):
    """The first reachable grasp plan (dict: approach, pitch, pre, grasp, lift points) using
    the ``allowed`` approaches from base pose ``base``; ``None`` if none."""
    half = target["half_extents"]
    support = target.get("support")
    support_z = support["center"][2] if support else position[2] - half[2]
    candidates = []
    if "top" in allowed:
        grasp = (position[0], position[1], position[2] + half[2] + GRASP_GAP)
        pre = (grasp[0], grasp[1], grasp[2] + PRE_GRASP)
        for pitch in (-HALF_PI, -1.35, -1.2):
            candidates.append({"approach": "top", "pitch": pitch, "pre": pre, "grasp": grasp,
                               "lift": [(grasp[0], grasp[1], grasp[2] + LIFT)]})
    shoulder = base_to_world(base, arm.shoulder)
    u = normalize2((position[0] - shoulder[0], position[1] - shoulder[1]))
    if "side" in allowed and u is not None:
        reach = box_support(target["yaw"], half, u) + GRASP_GAP
        # Low on the object's side, so it still hangs high enough with the arm at rest.
        z = max(position[2] - half[2] + max(min(half[2], hang_limit(arm, target, position)), 0.02),
                support_z + 0.02)
        grasp = (position[0] - u[0] * reach, position[1] - u[1] * reach, z)
        pre = (grasp[0] - u[0] * PRE_GRASP, grasp[1] - u[1] * PRE_GRASP, z)
        if support and support["inside"]:
            up = clamp(support["clearance"] - 2.0 * half[2] - 0.03, 0.0, 0.03)
            out = retract_distance(target, position, u)
            a = (grasp[0], grasp[1], z + up)
            b = (a[0] - u[0] * out, a[1] - u[1] * out, a[2])
            lift = [a, b, (b[0], b[1], z + LIFT)]
        else:
            lift = [(grasp[0], grasp[1], z + LIFT)]
        for pitch in (0.0, -0.25, 0.25):
            candidates.append({"approach": "side", "pitch": pitch, "pre": pre, "grasp": grasp,
                               "lift": lift})
    for c in candidates:
        if all(solve(arm, world_to_base(base, p), c["pitch"]) is not None
               for p in [c["pre"], c["grasp"]] + c["lift"]):
            return c
    return None


# --- the skill -------------------------------------------------------------------------------

def check_observation(obs):
    """Whether the observation's poses are finite numbers."""
    t, place = obs.get("target") or {}, obs.get("place")
    ok = finite(*obs["base"]) and finite(*obs["arm"]) and finite(*obs["grasp_point"]) \
        and finite(*t["position"], t["yaw"]) \
        and (t.get("joint_position") is None or finite(t["joint_position"])) \
        and (t.get("handle") is None or finite(*t["handle"])) \
        and (place is None or (finite(*place["position"]) and (
            place.get("joint_position") is None or finite(place["joint_position"]))))
    return ok and len(obs["arm"]) == 5


def check_request(req):
    """Raises ``ValueError`` for a request the skill cannot use."""
    robot, t = req["robot"], req["target"]
    a = robot["arm"]
    vals = [robot["base_radius"], robot["max_linear_velocity"], robot["max_angular_velocity"],
            robot["grasp_radius"], *a["shoulder"], *a["links"], *a["rest"]]
    for l in a["limits"]:
        vals += [l["lower"], l["upper"], l["max_velocity"]]
    if not finite(*vals) or robot["base_radius"] <= 0 or any(l <= 0 for l in a["links"]):
        raise ValueError("robot description has non-finite or non-positive values")
    tvals = [t["yaw"], *t["position"], *t["half_extents"]]
    for s in list(t.get("surfaces") or []) + ([t["support"]] if t.get("support") else []):
        tvals += [*s["center"], *s["half_size"], s["yaw"], s["clearance"]]
        for o in s["occupied"]:
            tvals += list(o)
    if not finite(*tvals) or any(h < 0 for h in t["half_extents"]):
        raise ValueError("target `%s` has non-finite or negative geometry" % t["name"])


def arm_cmd(q, **kw):
    """A position command for joints ``q``."""
    return command(arm={"position": list(q)}, **kw)


class PickSkill:
    """The pick skill: phases ``plan`` -> (``base`` ->) ``reach`` -> ``close`` -> ``lift``."""

    def __init__(self):
        self.state = None

    def begin(self, request):
        """Starts an attempt (raises on a request that is not a usable Pick)."""
        self.state = None
        if request.get("action") != "Pick":
            raise ValueError("py-pick cannot %s" % str(request.get("action")).lower())
        check_request(request)
        try:
            grid = Clearance(request["map"])
        except (ValueError, KeyError, TypeError):
            grid = None
        self.state = {"robot": request["robot"], "arm": Arm(request["robot"]["arm"]),
                      "target": request["target"], "grid": grid, "origin": None,
                      "phase": "plan", "plan": None, "moves": 0, "regrasped": False,
                      "finished": None}

    def end(self):
        """Ends the attempt."""
        self.state = None

    def step(self, obs):
        """One tick; the final status is latched; a non-finite observation fails the attempt."""
        st = self.state
        if st is None:
            raise RuntimeError("step before begin")
        if st["finished"] is not None:
            status, reason = st["finished"]
            return command(status=status, reason=reason)
        try:
            ok = check_observation(obs)
        except (KeyError, TypeError, IndexError):
            ok = False
        cmd = self._tick(obs) if ok else command(
            status="failed", reason="invalid observation: non-finite values")
        if cmd["status"]["status"] != "running":
            st["finished"] = (cmd["status"]["status"], cmd["status"].get("reason"))
        return cmd

    def _tick(self, obs):
        st, arm, target = self.state, self.state["arm"], self.state["target"]
        name, tid = target["name"], target["id"]
        base, q, gp = tuple(obs["base"]), tuple(obs["arm"]), tuple(obs["grasp_point"])
        holding = obs["gripper"].get("holding")
        pos = tuple(obs["target"]["position"])
        if st["origin"] is None:
            st["origin"] = (base[0], base[1])
        while True:
            phase = st["phase"]
            if phase == "plan":
                if holding is not None:
                    return command(status="failed", reason="the gripper already holds something")
                chosen = None
                for tier in approach_tiers(arm, target):
                    plan = plan_grasp_with(arm, target, pos, base, tier)
                    if plan is not None:
                        chosen = ("plan", plan)
                        break
                    if st["moves"] >= 2:
                        continue
                    pose = choose_pose(st["grid"], base, st["origin"], pos, MAX_SHIFT,
                                       st["robot"]["base_radius"] + 0.03,
                                       lambda b, tier=tier: plan_grasp_with(arm, target, pos, b, tier) is not None)
                    if pose is not None:
                        chosen = ("pose", pose)
                        break
                if chosen is None:
                    reason = ("%s is out of reach from here" % name if st["moves"] >= 2 else
                              "%s is out of reach: no grasp from any base pose within %s m"
                              % (name, MAX_SHIFT))
                    return command(status="failed", reason=reason)
                if chosen[0] == "plan":
                    plan = st["plan"] = chosen[1]
                    st["motion"] = ArmMotion(gp, q, [
                        ((gp[0], gp[1], plan["pre"][2]), plan["pitch"], 0.3),
                        (plan["pre"], plan["pitch"], 0.3),
                        (plan["grasp"], plan["pitch"], 0.08)])
                    st["phase"] = "reach"
                else:
                    st["moves"] += 1
                    st["mover"] = BaseMove(chosen[1], st["robot"]["base_radius"], 0.02)
                    st["phase"] = "base"
            elif phase == "base":
                kind, v = st["mover"].step(base, obs.get("lidar") or {})
                if kind == "moving":
                    return command(base=v)
                st["phase"] = "plan"  # arrived or blocked: plan again from here
            elif phase == "reach":
                motion, plan = st["motion"], st["plan"]
                # Track the object (it should not move, but if it does, follow it).
                if motion.remaining() == 1 and plan["approach"] == "top" \
                        and dist2(pos, plan["grasp"]) < 0.05:
                    motion.retarget_last((pos[0], pos[1], pos[2] + target["half_extents"][2] + GRASP_GAP))
                kind, s = motion.step(arm, base, q, gp)
                if kind == "moving":  # a gripper left closed must open before it can grasp
                    return arm_cmd(s, gripper="open" if obs["gripper"].get("closed") else "keep")
                if kind == "arrived":
                    st["phase"], st["ticks"] = "close", 0
                    return arm_cmd(s, gripper="close")
                if kind == "unreachable":
                    return command(status="failed", reason="the arm cannot reach %s" % name)
                return command(status="failed", reason="the arm stalled reaching for %s" % name)
            elif phase == "close":
                st["ticks"] += 1
                plan = st["plan"]
                if holding == tid:
                    st["motion"] = ArmMotion(gp, q, [(p, plan["pitch"], 0.12) for p in plan["lift"]])
                    st["phase"] = "lift"
                    continue
                if holding is not None:
                    return command(gripper="open", status="failed",
                                   reason="grasped something other than %s" % name)
                if st["ticks"] < 8:
                    return command()
                if obs["gripper"].get("refused") == "arm_through_link":  # no grasp from here can take
                    return command(gripper="open", status="failed",
                                   reason="the grasp of %s was refused: the arm passes through a "
                                          "door or drawer" % name)
                if st["regrasped"]:
                    return command(gripper="open", status="failed",
                                   reason="the grasp did not take on %s" % name)
                st["regrasped"] = True  # re-grasp right at the surface
                toward = [g - p for g, p in zip(plan["grasp"], plan["pre"])]
                n = max(math.sqrt(sum(t * t for t in toward)), 1e-9)
                plan["grasp"] = tuple(g + t / n * GRASP_GAP for g, t in zip(plan["grasp"], toward))
                st["motion"] = ArmMotion(gp, q, [(plan["grasp"], plan["pitch"], 0.05)])
                st["phase"] = "reach"
                return command(gripper="open")
            else:  # lift
                if holding != tid:
                    return command(status="failed", reason="lost %s while lifting" % name)
                kind, s = st["motion"].step(arm, base, q, gp)
                if kind == "moving":
                    return arm_cmd(s)
                if kind == "arrived":
                    return arm_cmd(s, status="done")
                # Lifted as far as the arm goes: done if it is off its support.
                if pos[2] >= target["position"][2] + 0.06:
                    return command(status="done")
                return command(status="failed", reason="cannot lift %s" % name)


if __name__ == "__main__":
    run_skill(PickSkill(), name="py-pick", actions=["Pick"])

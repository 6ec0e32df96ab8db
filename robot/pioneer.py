"""A Pioneer 3-DX in a pymunk world: a dynamic box driven through ``velocity_func``.

The body is a dynamic 0.455 m x 0.381 m box of 9 kg (``+x`` forward).  Each control step
(0.1 s) takes a command ``(turn_rate, speed)``, limits it by the robot's top speed, top
turn rate and accelerations, and holds it for the step; pymunk applies it inside
``velocity_func``, i.e. before contacts are solved, so the robot never tunnels through a
wall (a velocity set before ``step()`` does: research/ecosystem.md section 1).

Contacts are detected once shapes overlap, so the depth reached at the first contact is
at most the travel of one physics step.  When the robot is far from everything (its
bounding circle cannot reach a wall within the control step) the step is one physics step;
near geometry it is cut into substeps of at most ``max_substep_travel`` (2 mm) of travel of
any body point.  A contact with the static geometry (``space.on_collision``) marks the step
as a collision; the remaining substeps are skipped and the robot is stopped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rulebase.sets import Variable
from rulebase.validation import as_finite_float

from .world import WALL_TYPE, World, build_space

__all__ = ["ROBOT_TYPE", "PioneerSpec", "Simulator", "responses_for"]

ROBOT_TYPE = 1


@dataclass(frozen=True, slots=True)
class PioneerSpec:
    """The robot's body and drive limits (SI units).

    Parameters
    ----------
    length, width : float
        Body footprint (m), ``length`` along the heading.
    mass : float
        kg.
    max_speed, min_speed : float
        Forward speed limits (m/s); ``min_speed < 0`` allows reversing.
    max_turn_rate : float
        rad/s, both directions.
    max_accel : float
        Linear acceleration limit (m/s^2).
    max_turn_accel : float
        Angular acceleration limit (rad/s^2).
    """

    length: float = 0.455
    width: float = 0.381
    mass: float = 9.0
    max_speed: float = 1.2
    min_speed: float = 0.0
    max_turn_rate: float = 1.5
    max_accel: float = 1.5
    max_turn_accel: float = 6.0

    def __post_init__(self) -> None:
        for name in (
            "length",
            "width",
            "mass",
            "max_speed",
            "max_turn_rate",
            "max_accel",
            "max_turn_accel",
        ):
            v = as_finite_float(getattr(self, name), f"PioneerSpec {name}")
            if v <= 0.0:
                raise ValueError(f"PioneerSpec {name}: expected a number > 0, but got {v!r}")
        if not as_finite_float(self.min_speed, "PioneerSpec min_speed") < self.max_speed:
            raise ValueError(
                f"PioneerSpec: expected min_speed < max_speed, but got {self.min_speed!r} "
                f">= {self.max_speed!r}"
            )

    @property
    def half_diagonal(self) -> float:
        """Distance from the centre to a corner (m)."""
        return 0.5 * math.hypot(self.length, self.width)


def responses_for(spec: PioneerSpec) -> tuple[Variable, Variable]:
    """The skills' responses ``turn_rate`` (rad/s, + = left) and ``speed`` (m/s)."""
    w = spec.max_turn_rate
    turn = Variable(
        "turn_rate",
        -w,
        w,
        "rad/s",
        (
            ("hard-right", -w),
            ("right", -0.4 * w),
            ("straight", 0.0),
            ("left", 0.4 * w),
            ("hard-left", w),
        ),
        "the turn rate",
    )
    lo, hi = spec.min_speed, spec.max_speed
    labels = [("slow", 0.25 * hi), ("moderate", 0.5 * hi), ("fast", hi)]
    labels = ([("stop", 0.0)] if lo < 0.0 else [("stop", lo)]) + labels
    speed = Variable("speed", lo, hi, "m/s", tuple(labels), "the forward speed")
    return turn, speed


@dataclass(frozen=True, slots=True)
class _Chipmunk:
    """Chipmunk's C functions and the simulator's space and body as pymunk holds them."""

    lib: Any
    space: Any
    body: Any
    info: Any


def _chipmunk(space: Any, body: Any) -> _Chipmunk | None:
    """The C handles behind a pymunk space and body, or None if this pymunk hides them.

    The simulator's hot paths (the velocity function called on every physics step, the
    pose, the clearance test and the step itself) call the same Chipmunk functions as
    pymunk's properties and methods, without their Python layers.
    """
    try:
        from pymunk._chipmunk import ffi, lib

        return _Chipmunk(lib, space._space, body._body, ffi.new("cpPointQueryInfo *"))
    except (ImportError, AttributeError):
        return None


class Simulator:
    """The world, the robot body and its drive: the stateful part of a simulation.

    Parameters
    ----------
    world : World
    spec : PioneerSpec
    dt : float
        Control period (s).
    max_substep_travel : float
        Largest travel (m) of any body point in one physics step near geometry.

    Attributes
    ----------
    collided : bool
        True once the robot has touched the static geometry since :meth:`reset`.
    v, omega : float
        The velocity command held during the last step (after the limits).
    """

    def __init__(
        self,
        world: World,
        spec: PioneerSpec | None = None,
        dt: float = 0.1,
        max_substep_travel: float = 0.003,
    ) -> None:
        self.world = world
        self.spec = spec or PioneerSpec()
        self.dt = as_finite_float(dt, "Simulator dt")
        self.max_substep_travel = as_finite_float(max_substep_travel, "max_substep_travel")
        if self.dt <= 0.0 or self.max_substep_travel <= 0.0:
            raise ValueError(
                f"Simulator: expected dt > 0 and max_substep_travel > 0, but got {dt!r} and "
                f"{max_substep_travel!r}"
            )
        self._half_diagonal = self.spec.half_diagonal
        self._build()
        self.v = 0.0
        self.omega = 0.0
        self.collided = False
        self.time = 0.0

    def _build(self) -> None:
        """A fresh space and body (so that no contact cache survives a reset)."""
        import pymunk

        self.space = build_space(self.world)
        s = self.spec
        self.body = pymunk.Body(s.mass, pymunk.moment_for_box(s.mass, (s.length, s.width)))
        self.shape = pymunk.Poly.create_box(self.body, (s.length, s.width))
        self.shape.collision_type = ROBOT_TYPE
        self.shape.friction = 0.5
        self.shape.elasticity = 0.0
        self.shape.filter = pymunk.ShapeFilter(categories=0b10)
        self.body.velocity_func = self._velocity_func
        self.space.add(self.body, self.shape)
        self.space.on_collision(
            ROBOT_TYPE, WALL_TYPE, begin=self._on_begin, separate=self._on_separate
        )
        self._contacts = 0
        self._n_last = 1
        self._filter = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ 0b10)
        self._cp = _chipmunk(self.space, self.body)

    # -------------------------------------------------------------- callbacks
    def _velocity_func(self, body: Any, gravity: Any, damping: float, dt: float) -> None:
        cp = self._cp
        if cp is None:
            a = body.angle
            body.velocity = (self.v * math.cos(a), self.v * math.sin(a))
            body.angular_velocity = self.omega
            return
        # the calls pymunk's properties make, without their Python layers
        lib, b = cp.lib, cp.body
        a = lib.cpBodyGetAngle(b)
        lib.cpBodySetVelocity(b, (self.v * math.cos(a), self.v * math.sin(a)))
        lib.cpBodySetAngularVelocity(b, self.omega)

    def _on_begin(self, arbiter: Any, space: Any, data: Any) -> None:
        self.collided = True
        self._contacts += 1

    def _on_separate(self, arbiter: Any, space: Any, data: Any) -> None:
        self._contacts = max(0, self._contacts - 1)

    # ------------------------------------------------------------------ state
    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x, y, theta)`` of the body's centre, theta in rad (not wrapped)."""
        cp = self._cp
        if cp is None:
            p = self.body.position
            return float(p.x), float(p.y), float(self.body.angle)
        p = cp.lib.cpBodyGetPosition(cp.body)
        return float(p.x), float(p.y), float(cp.lib.cpBodyGetAngle(cp.body))

    def reset(self, x: float, y: float, theta: float, v: float = 0.0, omega: float = 0.0) -> None:
        """Place the robot at ``(x, y, theta)``, at rest or holding the velocity command
        ``(v, omega)`` (m/s, rad/s; :attr:`v` and :attr:`omega`, from which the next step's
        acceleration limits start; the body moves at it).

        The pose and command are the whole of the robot's state between steps without a
        contact: a fresh space, placed at the pose and command a run had after some step,
        takes the same next steps as that run (the physics is deterministic and keeps no
        contact cache away from the walls).

        Raises
        ------
        TypeError, ValueError
            A value that is not a finite real number, or a pose that overlaps the geometry.
        """
        x, y, theta = (as_finite_float(x, "reset x"), as_finite_float(y, "reset y"),
                       as_finite_float(theta, "reset theta"))
        v, omega = as_finite_float(v, "reset v"), as_finite_float(omega, "reset omega")
        self._build()
        self.body.position = (x, y)
        self.body.angle = theta
        if v or omega:
            self.body.velocity = (v * math.cos(theta), v * math.sin(theta))
            self.body.angular_velocity = omega
        else:
            self.body.velocity = (0.0, 0.0)
            self.body.angular_velocity = 0.0
        self.v = v
        self.omega = omega
        self.collided = False
        self.time = 0.0
        self._n_last = 1
        self.space.reindex_shapes_for_body(self.body)
        if self.overlaps():
            raise ValueError(
                f"start pose: expected the robot in free space, but at ({x!r}, {y!r}, "
                f"{theta!r}) it overlaps the world's geometry"
            )

    def overlaps(self) -> bool:
        """True if the body currently overlaps static geometry (penetration > 0)."""
        return any(q.contact_point_set.points for q in self.space.shape_query(self.shape))

    def penetration(self) -> float:
        """Deepest overlap of the body with the static geometry (m); 0 when free."""
        depth = 0.0
        for q in self.space.shape_query(self.shape):
            for pt in q.contact_point_set.points:
                depth = max(depth, abs(pt.distance))  # pymunk 7 reports it positive here
        return depth

    def clearance(self, limit: float) -> float | None:
        """Distance from the centre to the nearest geometry if below ``limit``, else None."""
        q = self.space.point_query_nearest(self.body.position, limit, self._filter)
        return None if q is None else float(q.distance)

    def _near(self, limit: float) -> bool:
        """True if some geometry is within ``limit`` of the centre (``clearance`` not None)."""
        cp = self._cp
        if cp is None:
            return self.clearance(limit) is not None
        lib = cp.lib
        pos = lib.cpBodyGetPosition(cp.body)
        return bool(lib.cpSpacePointQueryNearest(cp.space, pos, limit, self._filter, cp.info))

    def _space_step(self, h: float) -> None:
        """``space.step(h)``: the same Chipmunk step, without pymunk's bookkeeping of
        additions and removals during a step (the simulator makes none)."""
        cp = self._cp
        if cp is None:
            self.space.step(h)
        else:
            cp.lib.cpSpaceStep(cp.space, h)

    # ------------------------------------------------------------------- step
    def limit(self, turn_rate: float, speed: float) -> tuple[float, float]:
        """The command after the speed, turn-rate and acceleration limits."""
        s, dt = self.spec, self.dt
        # min(max(x, lo), hi) written out: max(x, lo) is lo if lo > x else x, min(x, hi)
        # is hi if hi < x else x (the builtins' choices, signed zeros and NaN included)
        v = speed
        if s.min_speed > v:
            v = s.min_speed
        if s.max_speed < v:
            v = s.max_speed
        w = turn_rate
        if -s.max_turn_rate > w:
            w = -s.max_turn_rate
        if s.max_turn_rate < w:
            w = s.max_turn_rate
        dv, dw = s.max_accel * dt, s.max_turn_accel * dt
        lo, hi = self.v - dv, self.v + dv
        if lo > v:
            v = lo
        if hi < v:
            v = hi
        lo, hi = self.omega - dw, self.omega + dw
        if lo > w:
            w = lo
        if hi < w:
            w = hi
        return w, v

    def step(self, turn_rate: float, speed: float) -> bool:
        """Advance one control period with the command; return True on a collision.

        The command is limited (:meth:`limit`) and held for the period.  After a
        collision the robot is stopped (``v = omega = 0``).
        """
        self.omega, self.v = self.limit(float(turn_rate), float(speed))
        half = self._half_diagonal
        travel = (abs(self.v) + abs(self.omega) * half) * self.dt
        reach = half + travel + 0.01
        hit_before = self.collided
        self.collided = False
        cp = self._cp
        near = True  # in contact: substeps, whatever the clearance
        if not self._contacts:
            # pymunk integrates positions before it calls velocity_func: give the command to
            # the body now, so that it acts in this step, not the next one (in contact, the
            # solved velocity is kept so nothing is pushed into the wall)
            self._velocity_func(self.body, None, 1.0, self.dt)
            if cp is not None:  # _near and _space_step, inline
                lib = cp.lib
                pos = lib.cpBodyGetPosition(cp.body)
                near = lib.cpSpacePointQueryNearest(cp.space, pos, reach, self._filter, cp.info)
            else:
                near = self._near(reach)
        if not near:
            if cp is not None:
                cp.lib.cpSpaceStep(cp.space, self.dt)
            else:
                self.space.step(self.dt)
            self._n_last = 1
        else:
            n = max(1, math.ceil(travel / self.max_substep_travel))
            if self._contacts:
                # warm starting scales cached contact impulses by h / h_previous: do not
                # lengthen the physics step while touching
                n = max(n, self._n_last)
            self._n_last = n
            h = self.dt / n
            for _ in range(n):
                self._space_step(h)
                if self.collided:
                    break
        self.time += self.dt
        hit = self.collided
        if hit:
            self.v = 0.0
            self.omega = 0.0
            self.body.velocity = (0.0, 0.0)
            self.body.angular_velocity = 0.0
        self.collided = hit or hit_before
        return hit

"""``NaoSim``: the seed's NAO in MuJoCo, driven like the real robot by joint position targets
every 10 ms, read out like the real robot (joint encoders, 8 FSRs, a torso IMU) plus the
simulator's truth (base pose, contact forces).

Configurations: :meth:`NaoSim.reset` takes a pinocchio configuration of
:class:`wpg_core.model.NaoModel` (nq = 29: base ``[x y z qx qy qz qw]`` then the 22 joints in the
contract order) and maps it onto MuJoCo's ``qpos`` (base ``[x y z qw qx qy qz]``, joints by name).

FSR readout (what each of the 8 sensors measures). MuJoCo resolves the sole box's contact with
the floor into a few point forces (the box corners); summed, they give the foot's true contact
wrench: the normal load F_z and the centre of pressure c in the sole frame. A rigid sole resting
on four sensors of equal stiffness carries the load f = (f_FL, f_FR, f_RL, f_RR) that balances
this wrench,

    Σ f_i = F_z,   Σ f_i x_i = F_z c_x,   Σ f_i y_i = F_z c_y,

with the sensors deflecting as a plane (f_i = λ_0 + λ_x x_i + λ_y y_i): the minimum-norm
solution f = Aᵀ (A Aᵀ)⁻¹ b of the 3 x 4 system above. A sensor cannot pull: if one would, the
load is carried by the others (non-negative least squares over the subsets of sensors). So the
FSR ZMP (eqs. 2.112-2.115, :func:`wpg_core.zmp_estimation.zmp_from_fsr`) equals the true centre
of pressure while that lies inside the sensors' quadrilateral and stops at its edge beyond, as
on the real robot. ``contact_zmp`` gives the true centre of pressure for comparison.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from wpg_core.joints import FSR_NAMES
from wpg_core.model import JOINT_NAMES, NaoModel
from wpg_core.zmp_estimation import zmp_from_fsr
from wpg_core.zmp_reference import convex_hull, signed_distance_to_polygon

from .config import PhysicsParams, load_physics_params
from .disturbance import Disturbance, DisturbanceRng, load_disturbance
from .mjcf import SOLE_FRAME, SOLE_GEOM, build_mjcf

SIDES = ("right", "left")
#: LoLA order of the 8 FSR readings: left FL FR RL RR, right FL FR RL RR.
FSR_SIDES = ("left", "right")


def xyzw_to_wxyz(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.array([q[3], q[0], q[1], q[2]])


def wxyz_to_xyzw(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.array([q[1], q[2], q[3], q[0]])


def _nonneg_split(A: np.ndarray, b: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Minimum-norm f >= 0 with A f = b, or the non-negative least-squares fit (rows scaled by
    ``scale``) over the sensor subsets when no exact non-negative split exists."""
    f = A.T @ np.linalg.solve(A @ A.T, b)
    if np.all(f >= -1e-12):
        return np.maximum(f, 0.0)
    As, bs = A * scale[:, None], b * scale
    best, best_res = np.zeros(A.shape[1]), np.inf
    n = A.shape[1]
    for size in range(n - 1, 0, -1):
        for subset in itertools.combinations(range(n), size):
            idx = list(subset)
            fs, *_ = np.linalg.lstsq(As[:, idx], bs, rcond=None)
            if np.any(fs < -1e-12):
                continue
            res = np.linalg.norm(As[:, idx] @ fs - bs)
            if res < best_res - 1e-12:
                best_res, best = res, np.zeros(n)
                best[idx] = np.maximum(fs, 0.0)
    return best


@dataclass
class SimState:
    """One read-out of the simulation (world frame unless said otherwise)."""

    time: float
    joints: np.ndarray  # (22,) measured joint angles, contract order
    joint_velocities: np.ndarray  # (22,)
    base: pin.SE3  # true pose of `base`
    base_velocity: np.ndarray  # (6,) [linear (world), angular (base frame)]
    fsr: np.ndarray  # (8,) N along each sole normal, LoLA order (L FL FR RL RR, R ...)
    gyro: np.ndarray  # (3,) rad/s, base frame
    accelerometer: np.ndarray  # (3,) m/s^2 specific force, base frame (+g up at rest)
    imu_orientation: np.ndarray  # (4,) [x y z w] orientation of the IMU (= base) in world
    contacts: dict[str, bool]  # side -> sole loaded (> contact_threshold N)
    foot_load: dict[str, float]  # side -> normal load (N)

    def fsr_of(self, side: str) -> np.ndarray:
        k = FSR_SIDES.index(side)
        return self.fsr[4 * k : 4 * k + 4]


class NaoSim:
    """The MuJoCo simulation of the seed's NAO (see the module docstring)."""

    def __init__(
        self,
        nao: NaoModel | None = None,
        physics: PhysicsParams | str | None = None,
        landmark=None,
        disturbance: Disturbance | str | None = None,
    ):
        import mujoco

        self._mj = mujoco
        self.nao = nao if nao is not None else NaoModel()
        self.physics = (
            physics if isinstance(physics, PhysicsParams) else load_physics_params(physics)
        )
        self.xml = build_mjcf(self.nao.params, self.physics, landmark)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        name = lambda t, n: mujoco.mj_name2id(m, t, n)  # noqa: E731
        J = mujoco.mjtObj
        jids = [name(J.mjOBJ_JOINT, j) for j in JOINT_NAMES]
        self.qadr = np.array([m.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([m.jnt_dofadr[j] for j in jids])
        self.act = np.array([name(J.mjOBJ_ACTUATOR, j) for j in JOINT_NAMES])
        root = name(J.mjOBJ_JOINT, "root")
        self.base_qadr, self.base_dadr = m.jnt_qposadr[root], m.jnt_dofadr[root]
        self.base_body = name(J.mjOBJ_BODY, "base")
        self.floor_geom = name(J.mjOBJ_GEOM, "floor")
        self.sole_geom = {s: name(J.mjOBJ_GEOM, SOLE_GEOM[s]) for s in SIDES}
        self.sole_site = {s: name(J.mjOBJ_SITE, SOLE_FRAME[s]) for s in SIDES}
        self.fsr_site = [name(J.mjOBJ_SITE, n) for n in FSR_NAMES]
        self._geom_side = {g: s for s, g in self.sole_geom.items()}
        self._sensor = {}
        for sname in ("imu_gyro", "imu_accel", "imu_quat"):
            sid = name(J.mjOBJ_SENSOR, sname)
            self._sensor[sname] = slice(m.sensor_adr[sid], m.sensor_adr[sid] + m.sensor_dim[sid])
        # FSR split matrices (sole frame): rows [1; x; y], and the row scales for the fit.
        self._fsr_A = {s: np.vstack([np.ones(4), self.nao.fsr[s].T]) for s in SIDES}
        self._fsr_scale = np.array([1.0, 20.0, 20.0])  # 1 N ~ 1 N m / 5 cm
        self._force6 = np.zeros(6)
        self._kv_over_kp = np.array(
            [self.physics.servos[j].kv / self.physics.servos[j].kp for j in JOINT_NAMES]
        )
        self._last_setpoint = np.zeros(len(JOINT_NAMES))
        self._last_targets: np.ndarray | None = None
        self.disturbance = (
            disturbance if isinstance(disturbance, Disturbance) else load_disturbance(disturbance)
        )
        self._apply_disturbance_to_model()
        self.time_origin = 0.0  # walk time 0 of the pushes (reset; replay: after settling)
        self._pending: deque[np.ndarray] = deque()

    def _apply_disturbance_to_model(self) -> None:
        """Gravity (slope), friction and servo softness of :attr:`disturbance` on the model."""
        d, m = self.disturbance, self.model
        self._slope_R = d.slope_rotation()
        m.opt.gravity[:] = d.gravity(self.nao.gravity)
        if d.friction is not None:
            for g in (self.floor_geom, *self.sole_geom.values()):
                m.geom_friction[g, 0] = d.friction
        if d.kp_scale != 1.0:
            s = d.kp_scale
            for j, a in zip(JOINT_NAMES, self.act):
                kp, kv = self.physics.servos[j].kp * s, self.physics.servos[j].kv * np.sqrt(s)
                m.actuator_gainprm[a, 0] = kp
                m.actuator_biasprm[a, 1] = -kp
                m.actuator_biasprm[a, 2] = -kv
            self._kv_over_kp = self._kv_over_kp / np.sqrt(s)
        self._noise = DisturbanceRng(d)

    # -- configuration ----------------------------------------------------------------------
    def qpos_from_pin(self, q_pin) -> np.ndarray:
        q_pin = np.asarray(q_pin, dtype=float)
        if q_pin.shape != (self.nao.model.nq,):
            raise ValueError(
                f"expected a pinocchio configuration of {self.nao.model.nq}, "
                f"got shape {q_pin.shape}"
            )
        qpos = np.array(self.model.qpos0)
        b = self.base_qadr
        qpos[b : b + 3] = q_pin[:3]
        quat = xyzw_to_wxyz(q_pin[3:7])
        qpos[b + 3 : b + 7] = quat / np.linalg.norm(quat)
        qpos[self.qadr] = q_pin[7:]
        return qpos

    def pin_from_qpos(self, qpos) -> np.ndarray:
        qpos = np.asarray(qpos, dtype=float)
        b = self.base_qadr
        return np.concatenate([qpos[b : b + 3], wxyz_to_xyzw(qpos[b + 3 : b + 7]), qpos[self.qadr]])

    def reset(self, q_pin, v_pin=None) -> SimState:
        """Put the robot at pinocchio configuration ``q_pin`` (velocity ``v_pin``, default
        rest; pinocchio's base twist is in the base frame), servos holding its joints."""
        mj = self._mj
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.qpos_from_pin(q_pin)
        if v_pin is not None:
            v_pin = np.asarray(v_pin, dtype=float)
            R = pin.Quaternion(*np.asarray(q_pin)[[6, 3, 4, 5]]).toRotationMatrix()
            d = self.base_dadr
            self.data.qvel[d : d + 3] = R @ v_pin[:3]  # MuJoCo: linear in world
            self.data.qvel[d + 3 : d + 6] = v_pin[3:6]  # angular in the body frame
            self.data.qvel[self.dadr] = v_pin[6:]
        self.data.ctrl[self.act] = np.asarray(q_pin)[7:]
        self._last_setpoint = np.array(np.asarray(q_pin)[7:])
        self._last_targets = None
        self._pending = deque(
            np.array(np.asarray(q_pin)[7:]) for _ in range(self.disturbance.latency_ticks)
        )
        self._noise = DisturbanceRng(self.disturbance)
        self.time_origin = 0.0
        self.data.xfrc_applied[:] = 0.0
        mj.mj_forward(self.model, self.data)
        return self._sensed(self.state())

    def _sensed(self, st: SimState) -> SimState:
        """``st`` with the disturbance's sensor noise (one draw per tick)."""
        d = self.disturbance
        if d.fsr_noise == 0.0 and d.imu_noise == 0.0 and d.imu_bias == 0.0:
            return st
        st.fsr = self._noise.fsr(st.fsr)
        st.imu_orientation, st.gyro, st.accelerometer = self._noise.imu(
            st.imu_orientation, st.gyro, st.accelerometer, self.nao.gravity
        )
        return st

    def step(self, joint_targets, dt: float = 0.01) -> SimState:
        """Send the position targets (22,) for ``dt``: round(dt / timestep) physics steps.

        ``servo.interpolate`` (physics.yaml): the servo setpoints ramp linearly from the
        previous targets to these over the period (as a motor board interpolating between two
        controller samples); otherwise they jump and hold. The force readout (FSRs, foot loads,
        contact centre of pressure) of the returned state is the mean over the period's steps
        (an FSR sampled at 100 Hz behind a low-pass filter), not one instant: an instant at a
        fixed phase of the 10 ms servo transient would be biased."""
        targets = np.asarray(joint_targets, dtype=float)
        if targets.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(targets)):
            raise ValueError(f"joint targets must be {len(JOINT_NAMES)} finite angles")
        if self.disturbance.latency_ticks:  # the servos get the command of N ticks ago
            self._pending.append(targets.copy())
            targets = self._pending.popleft()
        n = max(1, int(round(dt / self.model.opt.timestep)))
        pushes = self.disturbance.pushes
        xfrc = self.data.xfrc_applied
        # Velocity feed-forward: MuJoCo's servo is kp (u - q) - kv q̇; with u = q* + (kv/kp) q̇*
        # it is kp (q* - q) + kv (q̇* - q̇), a PD on the tracking error (no kv/kp lag).
        ff = np.zeros_like(targets)
        if self.physics.velocity_feedforward and self._last_targets is not None:
            ff = self._kv_over_kp * (targets - self._last_targets) / dt
        self._last_targets = targets.copy()
        acc = {s: np.zeros(4) for s in SIDES}  # [Σ f_n, Σ f_n p] world
        cop = np.zeros(3)  # [Σ f_z, Σ f_z x, Σ f_z y] world
        for i in range(n):
            if self.physics.interpolate:
                setpoint = self._last_setpoint + (i + 1) / n * (targets - self._last_setpoint)
            else:
                setpoint = targets
            self.data.ctrl[self.act] = setpoint + ff
            if pushes:
                xfrc[self.base_body, :3] = self.disturbance.push_force(
                    float(self.data.time) - self.time_origin
                )
            self._mj.mj_step(self.model, self.data)
            sums, c = self._contact_sums()
            for side in SIDES:
                acc[side] += sums[side]
            cop += c
        self._last_setpoint = targets.copy()
        # mean forces over the period; centres of pressure in the sole frames at its end
        self._mean = {
            "wrenches": self._wrenches_from_sums({k: v / n for k, v in acc.items()}),
            "cop": cop / n,
            "time": float(self.data.time),
        }
        if pushes:
            xfrc[self.base_body, :3] = 0.0
        return self._sensed(self.state())

    @property
    def time(self) -> float:
        return float(self.data.time)

    # -- read-out -------------------------------------------------------------------------------
    def base_pose(self) -> pin.SE3:
        b = self.base_qadr
        qpos = self.data.qpos
        quat = pin.Quaternion(qpos[b + 3], qpos[b + 4], qpos[b + 5], qpos[b + 6])
        return pin.SE3(quat.normalized().toRotationMatrix(), np.array(qpos[b : b + 3]))

    def sole_poses(self) -> dict[str, pin.SE3]:
        """True sole frames in world."""
        return {
            s: pin.SE3(
                np.array(self.data.site_xmat[i]).reshape(3, 3), np.array(self.data.site_xpos[i])
            )
            for s, i in self.sole_site.items()
        }

    def foot_contacts(self) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
        """side -> [(point, force on the foot)] of its sole's floor contacts, world frame."""
        out: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {s: [] for s in SIDES}
        geom_side = {g: s for s, g in self.sole_geom.items()}
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if self.floor_geom not in (g1, g2):
                continue
            foot = g2 if g1 == self.floor_geom else g1
            if foot not in geom_side:
                continue
            self._mj.mj_contactForce(self.model, self.data, i, self._force6)
            frame = np.array(c.frame).reshape(3, 3)  # rows: normal (geom1 -> geom2), t1, t2
            f = frame.T @ self._force6[:3]  # force of geom1 on geom2, world
            if foot == g1:
                f = -f
            out[geom_side[foot]].append((np.array(c.pos), f))
        return out

    def _contact_sums(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """One pass over the contacts now: per side [Σ f_n, Σ f_n p (3,)] (f_n along that sole's
        normal, p world points), and over both feet [Σ f_z, Σ f_z x, Σ f_z y]."""
        d = self.data
        sums = {s: np.zeros(4) for s in SIDES}
        cop = np.zeros(3)
        ncon = d.ncon
        if ncon == 0:
            return sums, cop
        con = d.contact
        g1, g2 = con.geom1[:ncon], con.geom2[:ncon]
        pos, frames = con.pos[:ncon], con.frame[:ncon]
        normals = {s: d.site_xmat[i].reshape(3, 3)[:, 2] for s, i in self.sole_site.items()}
        f6 = self._force6
        for i in range(ncon):
            a, b = int(g1[i]), int(g2[i])
            if a == self.floor_geom:
                foot, sign = b, 1.0
            elif b == self.floor_geom:
                foot, sign = a, -1.0
            else:
                continue
            side = self._geom_side.get(foot)
            if side is None:
                continue
            self._mj.mj_contactForce(self.model, d, i, f6)
            f = sign * (frames[i].reshape(3, 3).T @ f6[:3])  # force on the foot, world
            fn = float(f @ normals[side])
            sums[side] += [fn, fn * pos[i, 0], fn * pos[i, 1], fn * pos[i, 2]]
            cop += [f[2], f[2] * pos[i, 0], f[2] * pos[i, 1]]
        return sums, cop

    def _wrenches_from_sums(self, sums: dict[str, np.ndarray]):
        soles = self.sole_poses()
        out = {}
        for side, (load, *moment) in sums.items():
            if load > 0.0:
                pose = soles[side]
                c = pose.rotation.T @ (np.asarray(moment) / load - pose.translation)
                out[side] = (float(load), c[:2], None)
            else:
                out[side] = (0.0, np.full(2, np.nan), None)
        return out

    def foot_wrenches(self):
        """side -> (normal load N, centre of pressure (2,) in the sole frame or NaN, total
        contact force (3,) world) from the true contact forces."""
        soles = self.sole_poses()
        out = {}
        for side, contacts in self.foot_contacts().items():
            pose = soles[side]
            n = pose.rotation[:, 2]
            if not contacts:
                out[side] = (0.0, np.full(2, np.nan), np.zeros(3))
                continue
            pts = np.array([p for p, _ in contacts])
            fs = np.array([f for _, f in contacts])
            fn = fs @ n
            load = float(fn.sum())
            local = (pts - pose.translation) @ pose.rotation  # sole-frame points
            cop = (fn @ local[:, :2]) / load if load > 0 else np.full(2, np.nan)
            out[side] = (max(load, 0.0), cop, fs.sum(axis=0))
        return out

    def fsr(self, wrenches=None) -> np.ndarray:
        """(8,) FSR forces (N), LoLA order (see the module docstring)."""
        wrenches = wrenches if wrenches is not None else self.foot_wrenches()
        out = np.zeros(8)
        for k, side in enumerate(FSR_SIDES):
            load, cop, _ = wrenches[side]
            if load > 0.0:
                b = np.array([load, load * cop[0], load * cop[1]])
                out[4 * k : 4 * k + 4] = _nonneg_split(self._fsr_A[side], b, self._fsr_scale)
        return out

    def state(self) -> SimState:
        d = self.data
        wrenches = self._fresh_mean("wrenches") or self.foot_wrenches()
        fsr = self.fsr(wrenches)
        b = self.base_dadr
        thr = self.physics.contact_threshold
        return SimState(
            time=float(d.time),
            joints=np.array(d.qpos[self.qadr]),
            joint_velocities=np.array(d.qvel[self.dadr]),
            base=self.base_pose(),
            base_velocity=np.array(d.qvel[b : b + 6]),
            fsr=fsr,
            gyro=np.array(d.sensordata[self._sensor["imu_gyro"]]),
            accelerometer=np.array(d.sensordata[self._sensor["imu_accel"]]),
            imu_orientation=self._imu_attitude(d.sensordata[self._sensor["imu_quat"]]),
            contacts={s: wrenches[s][0] > thr for s in SIDES},
            foot_load={s: wrenches[s][0] for s in SIDES},
        )

    def _imu_attitude(self, quat_wxyz) -> np.ndarray:
        """The IMU's orientation [x y z w] against gravity (world's when the floor is level)."""
        q = wxyz_to_xyzw(quat_wxyz)
        if self.disturbance.slope_deg == 0.0:
            return q
        R = self._slope_R.T @ pin.Quaternion(q[3], *q[:3]).toRotationMatrix()
        p = pin.Quaternion(R)
        return np.array([p.x, p.y, p.z, p.w])

    def measured_zmp(self, fsr=None) -> tuple[np.ndarray, float]:
        """ZMP (2,) from the 8 FSRs (eqs. 2.112-2.115) at the true sole poses and the total
        load; (NaN, 0) when no foot is loaded."""
        fsr = self.fsr() if fsr is None else np.asarray(fsr, dtype=float)
        readings = {s: fsr[4 * k : 4 * k + 4] for k, s in enumerate(FSR_SIDES)}
        if not fsr.sum() > 0.0:
            return np.full(2, np.nan), 0.0
        return zmp_from_fsr(self.nao, self.sole_poses(), readings)

    def _fresh_mean(self, key):
        """The period mean of the last step while the simulation has not moved since."""
        mean = getattr(self, "_mean", None)
        if mean is not None and mean["time"] == float(self.data.time):
            return mean[key]
        return None

    def _contact_cop_sums(self) -> np.ndarray:
        """[Σ f_z, Σ f_z x, Σ f_z y] of the foot-floor contact forces now."""
        return self._contact_sums()[1]

    def contact_zmp(self) -> np.ndarray:
        """True centre of pressure (2,) of all foot-floor contact forces on z = 0 (NaN if
        none); after :meth:`step`, of the period's mean forces."""
        sums = self._fresh_mean("cop")
        sums = self._contact_cop_sums() if sums is None else sums
        if not sums[0] > 0.0:
            return np.full(2, np.nan)
        return sums[1:] / sums[0]

    def com(self) -> np.ndarray:
        """Whole-body CoM (3,) in world (MuJoCo's subtree CoM of the base)."""
        return np.array(self.data.subtree_com[self.base_body])

    def tilt(self) -> float:
        """Angle (rad) between the base z axis and the vertical."""
        R = self.base_pose().rotation
        return float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))

    def fallen(self) -> bool:
        return (
            self.base_pose().translation[2] < self.physics.fall_base_height
            or self.tilt() > self.physics.fall_tilt
        )

    def support_polygon(self, contacts: dict[str, bool] | None = None) -> np.ndarray | None:
        """Convex hull (M, 2) of the loaded soles at their true poses (None if none loaded)."""
        contacts = contacts if contacts is not None else self.state().contacts
        soles = self.sole_poses()
        corners = []
        for side in SIDES:
            if contacts[side]:
                pose = soles[side]
                local = np.column_stack([self.nao.sole.corners(side), np.zeros(4)])
                corners.append((local @ pose.rotation.T + pose.translation)[:, :2])
        return convex_hull(np.vstack(corners)) if corners else None


# -- replaying an offline walk --------------------------------------------------------------
@dataclass
class SimRun:
    """A walk played in MuJoCo, one row per 10 ms sample (plan samples, then the final hold)."""

    times: np.ndarray  # (N,) plan time of each sample
    n_plan: int  # samples that follow the plan (the rest hold its end)
    qpos: np.ndarray  # (N, nq) MuJoCo qpos (for pictures)
    q: np.ndarray  # (N, 29) pinocchio configuration (true base + joints)
    base_height: np.ndarray  # (N,)
    tilt: np.ndarray  # (N,) rad
    zmp_measured: np.ndarray  # (N, 2) FSR ZMP (NaN: no load)
    zmp_contact: np.ndarray  # (N, 2) true centre of pressure
    fsr: np.ndarray  # (N, 8)
    contacts: np.ndarray  # (N, 2) bool [right, left]
    margin_measured: np.ndarray  # (N,) signed distance of the FSR ZMP to the support polygon
    margin_contact: np.ndarray  # (N,) the same for the true centre of pressure
    joint_error: np.ndarray  # (N,) max |measured - commanded| joint angle (rad)
    fell: bool = False
    fell_time: float | None = None
    landmark: np.ndarray | None = None
    extras: dict = field(default_factory=dict)


def replay(
    result,
    sim: NaoSim | None = None,
    physics: PhysicsParams | str | None = None,
    hold: float = 1.0,
    progress=None,
    stabilizer=None,
) -> SimRun:
    """Play ``result.final.q`` (a :class:`wpg_core.pattern.WalkResult`) in MuJoCo.

    ``stabilizer`` (a :class:`wpg_core.stabilizer.Stabilizer`): closed loop, every tick's
    command is the stabilizer's correction of the feed-forward sample from the state measured
    at the end of the previous tick (the plan's configuration, ZMP_pc, support and phase of
    that time are its reference); None: the feed-forward replay (open loop).

    The robot starts at the plan's first configuration, holds it for ``settle_time``, then gets
    joint sample k as the position target for the 10 ms that end at sample k's time (the
    posture the robot must reach at the next tick), and after the plan holds the last posture
    for ``hold`` s. Stops early when the robot falls (base below ``fall.base_height`` or torso
    tilt above ``fall.tilt_deg``).
    """
    qs = np.asarray(result.final.q)
    times = np.asarray(result.times)
    T = float(result.timeline.sample_time)
    reference = None
    if stabilizer is not None:
        reference = {
            "q": qs,
            "zmp": np.asarray(result.zmp_pc),
            "support": np.asarray(result.support),
            "phase": np.asarray(result.phase),
        }
    return replay_joints(
        qs[0],
        qs[:, 7:],
        T,
        times=times,
        sim=sim,
        physics=physics,
        hold=hold,
        landmark=result.landmark,
        progress=progress,
        stabilizer=stabilizer,
        reference=reference,
    )


def replay_joints(
    q_start,
    joint_targets,
    sample_time: float,
    times=None,
    sim=None,
    physics=None,
    hold: float = 1.0,
    landmark=None,
    progress=None,
    stabilizer=None,
    reference=None,
) -> SimRun:
    """:func:`replay` from a start configuration (29,) and joint targets (K, 22).

    ``stabilizer`` needs ``reference``: {"q": (K, 29), "zmp": (K, 2), "support": (K,),
    "phase": (K,)} of the plan. ``extras`` of the run: ``commands`` (N, 22) sent, ``imu``
    (N, 10) [x y z w, gyro, accelerometer] as measured, and with a stabilizer its outputs
    (``stab_*``)."""
    sim = sim if sim is not None else NaoSim(physics=physics, landmark=landmark)
    targets = np.asarray(joint_targets, dtype=float)
    K = len(targets)
    times = np.arange(K) * sample_time if times is None else np.asarray(times, dtype=float)
    n_hold = int(round(hold / sample_time))
    st = sim.reset(q_start)
    for _ in range(int(round(sim.physics.settle_time / sample_time))):
        st = sim.step(targets[0], sample_time)
    sim.time_origin = sim.time  # the pushes' walk time 0
    if stabilizer is not None:
        from wpg_core.stabilizer import Measurement, Reference

        if reference is None:
            raise ValueError("a closed-loop replay needs the plan's reference")
        stabilizer.reset()
        stabilizer.last_command = targets[0].copy()
    N = K + n_hold
    rows: dict[str, list] = {
        k: []
        for k in ("qpos", "q", "h", "tilt", "zm", "zc", "fsr", "ct", "mm", "mc", "je", "cmd", "imu")
    }
    stab_rows: dict[str, list] = {
        k: []
        for k in (
            "status",
            "message",
            "zmp_cmd",
            "zmp_meas",
            "dcm",
            "dcm_ref",
            "base",
            "ankle",
            "clamped",
        )
    }
    fell, fell_time = False, None
    step = max(1, N // 50)
    for k in range(N):
        target = targets[min(k, K - 1)]
        if stabilizer is not None:
            j = min(max(k - 1, 0), K - 1)  # the plan at the measurement's time
            out = stabilizer.step(
                Measurement(st.joints, st.fsr, st.imu_orientation, st.gyro),
                Reference(
                    q=reference["q"][j],
                    zmp=reference["zmp"][j],
                    support=str(reference["support"][j]),
                    phase=str(reference["phase"][j]),
                    command=target,
                ),
            )
            target = out.command
            stab_rows["status"].append(out.status)
            stab_rows["message"].append(out.message)
            stab_rows["zmp_cmd"].append(out.zmp_command)
            stab_rows["zmp_meas"].append(out.zmp_measured)
            stab_rows["dcm"].append(out.dcm)
            stab_rows["dcm_ref"].append(out.dcm_reference)
            stab_rows["base"].append(out.base)
            stab_rows["ankle"].append(out.ankle)
            stab_rows["clamped"].append(out.clamped)
        rows["cmd"].append(np.array(target))
        st = sim.step(target, sample_time)
        rows["imu"].append(np.concatenate([st.imu_orientation, st.gyro, st.accelerometer]))
        zm, _ = sim.measured_zmp(st.fsr)
        zc = sim.contact_zmp()
        poly = sim.support_polygon(st.contacts)
        rows["qpos"].append(np.array(sim.data.qpos))
        rows["q"].append(sim.pin_from_qpos(sim.data.qpos))
        rows["h"].append(st.base.translation[2])
        rows["tilt"].append(sim.tilt())
        rows["zm"].append(zm)
        rows["zc"].append(zc)
        rows["fsr"].append(st.fsr)
        rows["ct"].append([st.contacts["right"], st.contacts["left"]])
        rows["mm"].append(
            signed_distance_to_polygon(zm, poly)
            if poly is not None and len(poly) >= 3 and np.all(np.isfinite(zm))
            else np.nan
        )
        rows["mc"].append(
            signed_distance_to_polygon(zc, poly)
            if poly is not None and len(poly) >= 3 and np.all(np.isfinite(zc))
            else np.nan
        )
        rows["je"].append(float(np.max(np.abs(st.joints - target))))
        if progress is not None and (k % step == 0 or k == N - 1):
            progress("physics", k + 1, N)
        if sim.fallen():
            fell, fell_time = True, float(times[0] + k * sample_time)
            break
    n = len(rows["h"])
    all_times = times[0] + np.arange(n) * sample_time
    all_times[: min(n, K)] = times[: min(n, K)]
    extras: dict = {"commands": np.array(rows["cmd"]), "imu": np.array(rows["imu"])}
    if stabilizer is not None:
        for key, values in stab_rows.items():
            extras[f"stab_{key}"] = np.array(values)
    return SimRun(
        times=all_times,
        n_plan=min(n, K),
        qpos=np.array(rows["qpos"]),
        q=np.array(rows["q"]),
        base_height=np.array(rows["h"]),
        tilt=np.array(rows["tilt"]),
        zmp_measured=np.array(rows["zm"]),
        zmp_contact=np.array(rows["zc"]),
        fsr=np.array(rows["fsr"]),
        contacts=np.array(rows["ct"], dtype=bool),
        margin_measured=np.array(rows["mm"]),
        margin_contact=np.array(rows["mc"]),
        joint_error=np.array(rows["je"]),
        fell=fell,
        fell_time=fell_time,
        landmark=None if landmark is None else np.asarray(landmark, dtype=float),
        extras=extras,
    )

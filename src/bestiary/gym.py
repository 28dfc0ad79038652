"""A Gymnasium environment of one developed creature in a task: its body, a policy for a brain.

    import gymnasium
    import bestiary.gym                      # registers the environments below

    env = gymnasium.make("bestiary/Walk-v0")                       # an example creature, walking
    env = gymnasium.make("bestiary/Swim-v0", genome="example:worm")
    env = gymnasium.make("bestiary/Cube-v0", genome=my_genome)     # the cube task, alone
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

(`gymnasium.make("bestiary.gym:bestiary/Walk-v0")` imports this module itself.) The ids are
`ENV_IDS`; each is `CreatureEnv` with its `task`, and every keyword of `CreatureEnv` passes
through `make`. Installed with the `gym` extra (`pip install 'bestiary[gym]'`).

What the environment is, step by step (bestiary.contest for the trial it replays):

- **The creature** (`genome`: a Genome, a genome file or "example:NAME"; by default
  `DEFAULT_CREATURES[task]`) is developed, checked and relaxed once, when the environment is made
  (`contest.prepare`; one that cannot enter the task is a ValueError). Every `reset` places it
  at the task's start (`placement_seed`, or a seed drawn from `reset(seed=...)` with
  `random_start=True`), exactly as a trial does.
- **An observation** is what its brain reads at a brain update: all its sensors, part by part
  (float64, shape (parts x 15,): element 15 p + i is part p's sensor i, the layout of
  `bestiary.genome.model`: joint angles 0..2 in radians, contacts 3..8 (+1 touching, -1 not),
  the unit direction to the task's target 9..11 (the cube; zeros for walk and swim) and to the
  opponent 12..14 (zeros: it is alone)). Reshaped to (parts, 15) they are `Brain.sensors`.
- **An action** is what its brain writes: one value per effector (motor), in [-1, 1] (values
  beyond are clipped, as the world clamps a brain's), a command that each motor's activation
  then follows (world.activation).
- **One step** is one brain update: `control_timestep` seconds, the physics steps between two
  updates (`ContestConfig.substeps`) with the action held; the episode lasts the task's
  `ContestConfig.seconds` (`max_steps` steps), and like a trial it ends early when nothing of
  the creature moved for `still_seconds` (`stop_when_still=False` runs on). Both ends are
  `truncated`; `terminated` is a disqualification (a guard of world.guards tripped, or MuJoCo
  warned), `info["disqualified"]` saying why.
- **The return is the task's score**, signed so that more is better: walk and swim, the distance
  travelled (m); the cube task alone, minus the distance to the cube after the control credit
  (m; `SIGN`). Each reward is the score now (as `Task.measure` would have it if the trial ended
  here) minus the return so far, so the rewards of an episode sum to its final score: the score
  the trial would give (`info["score"]`, bit for bit `ContestResult.distance[0]`; the sum of the
  rewards equals `SIGN[task]` times it up to the rounding of the last addition, usually exactly).
  A disqualified episode's return is `disqualified_return` (by default `DISQUALIFIED_RETURN`:
  0 for walk and swim, what their fitness gives a disqualified creature; -10 m for the cube,
  further than a creature gets from the cube in a trial).

Driven by the creature's own brain (`CreatureEnv.own_brain()`, fed each observation, its
effector values the action), an episode is the trial `bestiary.solo(genome, config)` runs, to
the bit: tests/test_gym.py holds it to that. How, without a change to the compiled loop
(world.loop): the environment's world carries a *puppet* brain in place of the creature's, no
neurons, every effector reading the constant 1 with the action as its weight, so the loop's own
brain update at each brain step writes exactly the action, then the loop's activation filter,
projections and guards run as in any trial. The observation of a step is sensed beforehand on a
scratch copy of the state (`mj_fwdPosition` on its qpos, then the loop's own compiled
`world.sensors.sense`): what the loop senses depends only on the position stage's results
(kinematics and contacts), which the momentum and energy projections between that stage and the
sensing do not change (they correct velocities, and shift the root's position only after the
step's kinematics). One more position stage per brain update is the environment's cost;
contests pay nothing for it.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from typing import Any

import gymnasium
import mujoco
import numba
import numpy as np
from gymnasium import spaces

from bestiary import contest
from bestiary.brain import Brain
from bestiary.develop.phenotype import ONE_SLOT, Phenotype, Wiring
from bestiary.genome import io
from bestiary.genome.model import CONTACT_SENSOR_0, SENSORS_PER_PART, Genome
from bestiary.trial import ContestConfig, Ended
from bestiary.world import guards, sensors, tables
from bestiary.world.loop import ACTIVE, STILL, WARNED, Ticker, source_tag

__all__ = ["DEFAULT_CREATURES", "DISQUALIFIED_RETURN", "ENV_IDS", "SIGN", "BrainPolicy", "CreatureEnv", "register"]

TASKS = ("walk", "swim", "cube")  # the tasks of one creature alone that the environment plays
ENV_IDS = {"bestiary/Walk-v0": "walk", "bestiary/Swim-v0": "swim", "bestiary/Cube-v0": "cube"}
# the packaged example each task's environment plays by default (one that does the task well)
DEFAULT_CREATURES = {"walk": "example:legs_many", "swim": "example:worm", "cube": "example:legs_many"}
SIGN = {"walk": 1.0, "swim": 1.0, "cube": -1.0}  # return = SIGN x the task's score: more is better
DISQUALIFIED_RETURN = {"walk": 0.0, "swim": 0.0, "cube": -10.0}
ANGLE_BOUND = 2.0 * math.pi  # rad: the observation space's bound on a joint angle (limits are at most pi)


def _make_sense(tag: str):
    """The loop's sensing (world.sensors.sense), compiled and cached like the loop's entries
    (world.loop's docstring: `tag` hashes the sources compiled into it)."""

    @numba.njit(cache=True)
    def sense(buf, cf, ci, ncon, I, S, fa, fb):
        if len(tag) == 0:
            return
        sensors.sense(buf, cf, ci, ncon, I, S, fa, fb)

    return sense


_sense = _make_sense(source_tag((sensors, tables)))


def puppet_wiring(n_parts: int, dofs: int) -> Wiring:
    """A brain of no neurons whose effector j reads the constant 1 with weight w_j: its update
    writes exactly the weights (1.0 x w is w), so the weights are the action."""
    return Wiring(functions=np.zeros(0, np.int8), sources=np.zeros((0, 3), np.int32), weights=np.zeros((0, 3)),
                  effector_sources=np.full(dofs, ONE_SLOT, np.int32), effector_weights=np.zeros(dofs),
                  neuron_part=np.zeros(0, np.int32), n_parts=n_parts)  # fmt: skip


class BrainPolicy:
    """A creature's own evolved brain as a policy of its environment: `policy(obs) -> action`.

    Each call writes the observation into the brain's sensors, steps it once by
    `control_timestep` (`Brain.step`: two substeps, as the loop steps it) and returns a copy of
    its effector values. `reset()` before each episode (the brain's state back to zeros, as at
    the start of every trial)."""

    def __init__(self, wiring: Wiring, control_timestep: float) -> None:
        self.brain = Brain(wiring)
        self.control_timestep = control_timestep

    def reset(self) -> None:
        self.brain.reset()

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        self.brain.sensors[:] = np.asarray(observation, np.float64).reshape(self.brain.sensors.shape)
        return self.brain.step(self.control_timestep).copy()


class CreatureEnv(gymnasium.Env):
    """One developed creature in a task of one creature (walk, swim, the cube alone), driven by
    a policy in place of its brain (module docstring).

    `genome`: a Genome, a developed Phenotype, a genome file's path or "example:NAME" (None:
    `DEFAULT_CREATURES[task]`); `task`: "walk", "swim" or "cube" (None: `config.task`, else
    "walk"); `config`: the trial's ContestConfig (its task replaced by `task`; `max_cost` must be
    None); `disqualified_return`: the return of a disqualified episode (None:
    `DISQUALIFIED_RETURN[task]`); `stop_when_still`: end early, as a trial does, after
    `still_seconds` without movement; `random_start`: each `reset` draws a placement seed from
    its generator (`reset(seed=...)`) instead of `config.placement_seed` (a start turned and
    shifted a little); `reset(options={"placement_seed": k})` sets one for that episode.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # nothing to render

    def __init__(self, genome: Genome | Phenotype | str | os.PathLike[str] | None = None, task: str | None = None,
                 config: ContestConfig | None = None, *, disqualified_return: float | None = None,
                 stop_when_still: bool = True, random_start: bool = False, render_mode: str | None = None) -> None:  # fmt: skip
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r}; this environment renders nothing (None)")
        task = task if task is not None else (config.task if config is not None else "walk")
        if task not in TASKS:
            raise ValueError(f"task: {task!r} is not one of {', '.join(TASKS)}")
        config = replace(config if config is not None else ContestConfig(), task=task)
        if config.max_cost is not None:
            raise ValueError("config.max_cost: the environment runs whole trials; leave it None")
        if genome is None:
            genome = DEFAULT_CREATURES[task]
        if isinstance(genome, (str, os.PathLike)):
            genome = io.load(genome)
        self.task, self.config = task, config
        self.genome = genome if isinstance(genome, Genome) else None
        ready = contest.prepare(genome, config)
        if ready.reason is not None or ready.phenotype is None:
            raise ValueError(f"the creature cannot enter the {task} task: {ready.reason}")
        self.phenotype: Phenotype = ready.phenotype
        n_parts, dofs = len(self.phenotype.body.parts), self.phenotype.body.dofs
        self._puppet = contest.Prepared(replace(self.phenotype, wiring=puppet_wiring(n_parts, dofs)), None, None,
                                        ready.qpos, ready.cost)  # fmt: skip
        self.sign = SIGN[task]
        self.disqualified_return = (DISQUALIFIED_RETURN[task] if disqualified_return is None
                                    else float(disqualified_return))  # fmt: skip
        self.stop_when_still, self.random_start = stop_when_still, random_start
        self.render_mode = None
        self.substeps = config.substeps
        self.total_steps = round(config.seconds / config.timestep)  # physics steps of a whole trial
        self.max_steps = -(-self.total_steps // self.substeps)  # environment steps of a whole episode
        self.control_timestep = self.substeps * float(config.timestep)  # the loop's brain clock (world.tables.pack)
        self._dofs = dofs
        self.action_space = spaces.Box(-1.0, 1.0, (dofs,), np.float64)
        low = np.full((n_parts, SENSORS_PER_PART), -1.0)
        low[:, :CONTACT_SENSOR_0] = -ANGLE_BOUND
        self._low, self._high = low.ravel(), -low.ravel()
        self.observation_space = spaces.Box(self._low, self._high, dtype=np.float64)
        self.world: contest.World | None = None
        self._done = True

    # -----------------------------------------------------------------------------------------

    def own_brain(self) -> BrainPolicy:
        """The creature's own evolved brain as this environment's policy (`BrainPolicy`)."""
        return BrainPolicy(self.phenotype.wiring, self.control_timestep)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        config = self.config
        if options and "placement_seed" in options:
            config = replace(config, placement_seed=options["placement_seed"])
        elif self.random_start:
            config = replace(config, placement_seed=int(self.np_random.integers(2**31 - 1)))
        reasons: list[str | None] = [None, None]
        world, _ = contest._enter((self._puppet,), config, contest._Budget(None), reasons)
        if world is None:  # prepared and developed: cannot happen
            raise RuntimeError(f"the creature could not be placed: {reasons[0]}")
        self.world = world
        for brain in world.brains:
            brain.reset()
        # the puppet's effector weights (its float buffer ends with them, then its effectors)
        floats, dofs = world.brains[0].floats, self._dofs
        self._act = floats[floats.size - 2 * dofs : floats.size - dofs]
        # the scratch state the observation and the running score are read from, and its sensing
        m = world.model
        self._scratch = mujoco.MjData(m)
        self._scratch_world = replace(world, data=self._scratch)
        self._scratch_brain = Brain(world.phenotypes[0].wiring)
        self._scratch_ticker = Ticker(m, self._scratch, world.creatures, [self._scratch_brain], world.target_body,
                                      config.guard)  # fmt: skip
        world.ticker.start()
        self._step, self._return, self._done = 0, 0.0, False
        observation, score = self._peek()
        return observation, self._info(score, None, None)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self._done or self.world is None:
            raise RuntimeError("the episode is over: call reset()")
        world = self.world
        self._act[:] = np.clip(np.asarray(action, np.float64).reshape(self._dofs), -1.0, 1.0)
        n = min(self.substeps, self.total_steps - self._step)
        stop = STILL if self.stop_when_still else 0
        result, done = world.ticker.advance(ACTIVE, self._step, n, stop)
        self._step += done
        if self._step == self.total_steps and done == n and not result:
            result, _ = world.ticker.advance(ACTIVE, self._step, 0, stop, final=True)  # the final state's guards
        reason = self._reason(result)
        if reason is not None:
            self._done = True
            reward = self.disqualified_return - self._return
            self._return += reward
            observation, score = self._peek()
            observation = np.clip(np.nan_to_num(observation), self._low, self._high)  # a broken state's: in the space
            return observation, reward, True, False, self._info(math.inf, Ended.DISQUALIFIED, reason)
        ended = Ended.STILL if result & STILL else Ended.TIME if self._step == self.total_steps else None
        if ended is None:
            observation, score = self._peek()
        else:  # the trial's end, scored as the trial scores it
            self._done = True
            observation, _ = self._peek()
            mujoco.mj_forward(world.model, world.data)
            score = float(world.task.measure(world).score[0])
        reward = self.sign * score - self._return
        self._return += reward
        return observation, reward, False, ended is not None, self._info(score, ended, None)

    def close(self) -> None:
        self.world = None
        self._done = True

    # -----------------------------------------------------------------------------------------

    def _reason(self, result: int) -> str | None:
        """Why the creature is out after a loop call's `result`, or None (contest._run, _reasons)."""
        assert self.world is not None
        bits = Ticker.bits(result, 0)
        if bits:
            return guards.reason(bits)
        if result & WARNED:
            found = guards.warning_reason(self.world.data)
            return found[0] if found is not None else "MuJoCo warning"
        return None

    def _peek(self) -> tuple[np.ndarray, float]:
        """(the observation, the task's score) of the current state: sensed as the loop senses at
        the next step's start, from the position stage of a scratch copy of the state."""
        assert self.world is not None
        m, d, s = self.world.model, self.world.data, self._scratch
        s.qpos[:] = d.qpos
        s.qvel[:] = d.qvel
        if m.nmocap:
            s.mocap_pos[:] = d.mocap_pos
            s.mocap_quat[:] = d.mocap_quat
        s.time = d.time
        mujoco.mj_fwdPosition(m, s)
        t = self._scratch_ticker
        _sense(t.buf, t.cf, t.ci, s.ncon, t.I, t.S, t.fa, t.fb)
        observation = self._scratch_brain.sensors.reshape(-1).copy()
        return observation, float(self.world.task.measure(self._scratch_world).score[0])

    def _info(self, score: float, ended: Ended | None, reason: str | None) -> dict[str, Any]:
        return {"score": score, "steps": self._step, "time": self._step * self.config.timestep,
                "ended": None if ended is None else str(ended), "disqualified": reason}  # fmt: skip


def register() -> None:
    """Register `ENV_IDS` with gymnasium (done when this module is imported; again is harmless)."""
    for env_id, task in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point="bestiary.gym:CreatureEnv", kwargs={"task": task})


register()

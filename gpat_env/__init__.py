"""The general part assembly task: shapes, samples, metrics, the MuJoCo env and the CLI.

Importing this package registers ``GPATAssembly-v0`` with Gymnasium and loads neither MuJoCo,
torch nor matplotlib; the environment's modules are imported by ``gym.make``. Without a
display, MuJoCo renders off-screen with EGL unless ``MUJOCO_GL`` names another backend
(:func:`gpat_env.data.gl.headless`: the scanner and the env's pictures work in a plain script).
"""

from gymnasium.envs.registration import register, registry

from gpat_env.data.gl import headless
from gpat_env.sim.env_config import MAX_EPISODE_STEPS

headless()  # before anything imports MuJoCo; a set MUJOCO_GL or DISPLAY is left alone

ENV_ID = "GPATAssembly-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="gpat_env.sim.env:GPATAssemblyEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

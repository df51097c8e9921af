"""Benchmark of the Drake arm + depth camera world (paper 001, Sec. V): frames per second.

For each image size (64 x 48, the default, and 160 x 120, paper scale here) ``n_frames``
motor-babbling frames are timed on one core, four ways:

- ``todays_setting``: the world as it rendered before issue 18, in a child process of its own
  (the setting is per process): Mesa's software renderer (llvmpipe) hands every image to one
  rasterizer thread per core, and the renderer starts up (VTK pipeline, shader compilation) in
  the first timed frame;
- ``dynamic``: :meth:`WamWorld.step` as :func:`simulate_babbling` runs it, rasterizing in the
  calling thread (``envs_drake.plumbing.render_in_calling_thread``), the renderer started when
  the world is built (``build_s``): PD servo, gravity feed-forward, cable stretch, divergence
  checks, 1/30 s of SAP steps, then a depth render;
- ``physics_only``: the same frames with ``render=False`` (what the renders cost is the
  difference);
- ``kinematic_reference``: the plain baseline: the true joint angles recorded by the dynamic
  run are put into the plant with ``SetPositions`` and rendered, no dynamics at all.

The images of ``todays_setting`` and ``kinematic_reference`` must equal the dynamic run's bit for
bit (same states, same renderer): the model is unchanged, only how the renderer runs.

The goal is >= 300 dynamic fps at 64 x 48. Wall time depends on what else runs on the machine,
so the process CPU time, the preemptions per frame and the load average are recorded beside it.
The projection gives the minutes for the paper's 30,000 frames at 160 x 120 (one job per core,
chunks in parallel). The summary (``seconds``, ``target_seconds``, ``meets_target``) is the
dynamic run's wall seconds per frame at 64 x 48 and whether its CPU time meets the goal.

Usage: ``run(output, n_frames=..., seed=...)``, or
python benchmarks/bench_wam.py --output results/bench/wam.json
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from envs_drake.wam import MotorBabbler, WamParams, WamWorld
from psrcore.utils import limit_blas_threads, save_json
from psrcore.utils.cli import command_line_parser

TARGET_FPS_SMALL = 300.0
PAPER_FRAMES = 30_000
SIZES = ((64, 48), (160, 120))


def _preemptions():
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("nonvoluntary_ctxt_switches"):
                return int(line.split()[1])
    return 0


def _timed(run, n_frames):
    wall, cpu, preempted = time.perf_counter(), time.process_time(), _preemptions()
    result = run()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return result, {
        "wall_s": wall,
        "cpu_s": cpu,
        "fps": n_frames / wall,
        "cpu_fps": n_frames / cpu,
        "preemptions_per_frame": (_preemptions() - preempted) / n_frames,
    }


class _TodaysWorld(WamWorld):
    """The world before issue 18: its renderer starts up in the first frame it renders."""

    def _start_renderer(self):
        pass


def _babbling(world, params, n_frames):
    """Commands drawn from the world's Generator (which then draws the stretch noise)."""
    babbler = MotorBabbler(params, world.rng, world.is_clear)
    return np.array([babbler.next_command() for _ in range(n_frames)])


def _dynamic(world, commands):
    world.reset(commands[0])
    images, positions = [], []
    for command in commands:
        images.append(world.step(command))
        positions.append(world.joint_positions().copy())
    return np.array(images), np.array(positions)


def _todays_setting(directory, size, n_frames, seed):
    """Child process: time today's setting at ``size``; images and timing to ``directory``."""
    width, height = size
    params = WamParams(seed=seed, image_width=width, image_height=height)
    with limit_blas_threads(1):
        world = _TodaysWorld(params)
        commands = _babbling(world, params, n_frames)
        (images, _), timing = _timed(lambda: _dynamic(world, commands), n_frames)
    np.save(Path(directory) / "images.npy", images, allow_pickle=False)
    (Path(directory) / "timing.json").write_text(json.dumps(timing))


def _run_todays_setting(n_frames, seed, width, height):
    """Today's setting in a child process with llvmpipe's default threads (one per core)."""
    with tempfile.TemporaryDirectory() as directory:
        command = [sys.executable, __file__, "--todays-setting", directory]
        command += ["--size", str(width), str(height), "--n-frames", str(n_frames)]
        command += ["--seed", str(seed), "--output", os.devnull]
        env = {**os.environ, "LP_NUM_THREADS": str(os.cpu_count())}
        subprocess.run(command, check=True, env=env)
        timing = json.loads((Path(directory) / "timing.json").read_text())
        return np.load(Path(directory) / "images.npy", allow_pickle=False), timing


def bench_size(params, n_frames, todays_images, todays_timing):
    """Time ``n_frames`` of babbling at one image size; returns a JSON-ready dict."""
    start = time.perf_counter()
    world = WamWorld(params)  # its renderer starts here
    build_s = time.perf_counter() - start
    commands = _babbling(world, params, n_frames)

    def physics_only():
        world.reset(commands[0])
        for command in commands:
            world.step(command, render=False)

    (images, positions), dynamic_timing = _timed(lambda: _dynamic(world, commands), n_frames)
    _, physics_timing = _timed(physics_only, n_frames)
    plant, context, arm = world.handles.plant, world.plant_context, world.handles.arm

    def kinematic():
        rendered = []
        for q in positions:
            plant.SetPositions(context, arm, q)
            rendered.append(world.observe())
        return np.array(rendered)

    reference_images, reference_timing = _timed(kinematic, n_frames)
    return {
        "image_size": [params.image_width, params.image_height],
        "n_frames": n_frames,
        "time_step_s": params.time_step,
        "build_s": build_s,  # with the renderer's start-up
        "todays_setting": todays_timing,
        "dynamic": dynamic_timing,
        "physics_only": physics_timing,
        "kinematic_reference": reference_timing,
        "speedup_over_todays_setting": dynamic_timing["fps"] / todays_timing["fps"],
        "render_cpu_ms_per_frame": 1e3
        * (dynamic_timing["cpu_s"] - physics_timing["cpu_s"])
        / n_frames,
        "todays_images_identical": bool(np.array_equal(images, todays_images)),
        "reference_images_identical": bool(np.array_equal(images, reference_images)),
    }


def run(output, *, n_frames=300, seed=0):
    """Time ``n_frames`` of babbling at each image size, four ways; write the JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    n_frames : int
        Frames timed per image size and way.
    seed : int
        Seed of the world (its babbling and stretch noise).

    Returns
    -------
    dict
        What was written: the summary, ``sizes`` (one dict per image size), the targets and
        the projection for the paper's frames.
    """
    results = []
    load_at_start = list(os.getloadavg())
    for width, height in SIZES:
        todays_images, todays_timing = _run_todays_setting(n_frames, seed, width, height)
        params = WamParams(seed=seed, image_width=width, image_height=height)
        with limit_blas_threads(1):
            results.append(bench_size(params, n_frames, todays_images, todays_timing))
    small, paper = results
    wall_minutes = PAPER_FRAMES / paper["dynamic"]["fps"] / 60
    cpu_minutes = PAPER_FRAMES / paper["dynamic"]["cpu_fps"] / 60
    # wall fps shrinks when other jobs share the cores; CPU fps is what one free core gives
    meets_target_cpu = small["dynamic"]["cpu_fps"] >= TARGET_FPS_SMALL
    summary = {
        "seconds": 1.0 / small["dynamic"]["fps"],
        "target_seconds": 1.0 / TARGET_FPS_SMALL,
        "meets_target": meets_target_cpu,
        "sizes": results,
        "target_fps_64x48": TARGET_FPS_SMALL,
        "seconds_per_frame_64x48": 1.0 / small["dynamic"]["fps"],
        "target_seconds_per_frame": 1.0 / TARGET_FPS_SMALL,
        "meets_target_wall": small["dynamic"]["fps"] >= TARGET_FPS_SMALL,
        "meets_target_cpu": meets_target_cpu,
        "paper_30000_frames_160x120_minutes": {
            "one_core_wall": wall_minutes,
            "one_core_cpu": cpu_minutes,
            "two_cores_cpu": cpu_minutes / 2,
        },
        "load_average_at_start": load_at_start,
        "load_average_1min_at_end": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
    }
    save_json(output, summary)
    for result in results:
        width, height = result["image_size"]
        print(
            f"{width}x{height}: dynamic {result['dynamic']['fps']:.0f} fps"
            f" (cpu {result['dynamic']['cpu_fps']:.0f}), physics only"
            f" {result['physics_only']['fps']:.0f}, kinematic reference"
            f" {result['kinematic_reference']['fps']:.0f}, today's setting"
            f" {result['todays_setting']['fps']:.0f}"
            f" (cpu {result['todays_setting']['cpu_fps']:.0f})"
        )
    print(
        f"30,000 frames at 160x120: {wall_minutes:.1f} min wall on one core"
        f" ({cpu_minutes:.1f} min of CPU)"
    )
    return summary


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default); with
    ``--todays-setting`` the child process of one image size (``_run_todays_setting``)."""
    parser = command_line_parser(run, __doc__.splitlines()[0])
    parser.add_argument("--todays-setting", help=argparse.SUPPRESS)  # child: output directory
    parser.add_argument("--size", type=int, nargs=2, help=argparse.SUPPRESS)
    options = vars(parser.parse_args(argv))
    if "todays_setting" in options:  # the child: its timing to that folder, no JSON
        _todays_setting(
            options["todays_setting"], options["size"], options["n_frames"], options["seed"]
        )
    else:
        run(**options)


if __name__ == "__main__":
    main()

"""Renders release the GIL and stop promptly when a signal handler raises (Ctrl-C)."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import tetcast
from conftest import box_mesh, box_scene

SIGNAL_AFTER = 0.3   # seconds into the render
PROMPT = 1.0         # the render must stop within this much after the signal


def render_interrupted(r, scene, after):
    """Renders `scene` with a SIGINT sent `after` seconds in; the render must raise
    KeyboardInterrupt."""
    timer = threading.Timer(after, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            r.render(scene)
    finally:
        timer.cancel()


@pytest.fixture(scope="module")
def slow():
    """A Renderer and a scene that would take about 5 s uninterrupted (reference quadrature):
    the image size is chosen from the time of a 96 x 96 render, so a fast machine gets more
    rays."""
    r = tetcast.Renderer(box_mesh(8))
    scene = box_scene(width=96, height=96, integrator="reference", threads=2)
    del scene["mesh"]
    t0 = time.monotonic()
    r.render(scene)
    small = time.monotonic() - t0
    side = min(4096, int(96 * (5.0 / small) ** 0.5) + 1)
    estimate = small * (side / 96) ** 2
    assert estimate > SIGNAL_AFTER + 2 * PROMPT, (
        f"the render takes about {estimate:.2f} s: too fast to show an interruption")
    scene["image"] = {"width": side, "height": side}
    return r, scene


def test_sigint_raises_keyboard_interrupt_promptly(slow):
    r, scene = slow
    t0 = time.monotonic()
    render_interrupted(r, scene, SIGNAL_AFTER)
    elapsed = time.monotonic() - t0
    assert elapsed < SIGNAL_AFTER + PROMPT, f"stopped after {elapsed:.2f} s"


class Stop(Exception):
    pass


def test_any_raising_signal_handler_stops_the_render(slow):
    r, scene = slow

    def handler(signum, frame):
        raise Stop("timer")

    old = signal.signal(signal.SIGALRM, handler)
    t0 = time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, SIGNAL_AFTER)
    try:
        with pytest.raises(Stop, match="timer"):
            tetcast.render(dict(scene, mesh="unused"), mesh=box_mesh(8))
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert time.monotonic() - t0 < SIGNAL_AFTER + PROMPT + 1.0  # + mesh preparation


def test_a_handler_that_does_not_raise_lets_the_render_finish():
    r = tetcast.Renderer(box_mesh(4))
    scene = box_scene(width=64, height=64, integrator="reference", threads=1)
    del scene["mesh"]
    calls = []
    old = signal.signal(signal.SIGALRM, lambda s, f: calls.append(s))
    signal.setitimer(signal.ITIMER_REAL, 0.02)
    try:
        img, _ = r.render(scene)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    ref, _ = r.render(scene)
    assert np.array_equal(img, ref)


def test_renderer_works_after_an_interrupt(slow):
    r, scene = slow
    small = dict(scene, image={"width": 24, "height": 24})
    render_interrupted(r, scene, 0.1)
    after, _ = r.render(small)
    fresh, _ = tetcast.Renderer(box_mesh(8)).render(small)
    assert np.array_equal(after, fresh) and after[..., 3].max() > 0.5


def test_gil_is_released_while_rendering():
    r = tetcast.Renderer(box_mesh(8))
    scene = box_scene(width=256, height=256, integrator="reference", threads=1)
    del scene["mesh"]
    count = 0
    stop = False

    def spin():
        nonlocal count
        while not stop:
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        time.sleep(0.05)
        before = count
        t0 = time.monotonic()
        r.render(scene)
        elapsed = time.monotonic() - t0
        after = count
    finally:
        stop = True
        t.join()
    assert elapsed > 0.2, "render too short to measure"
    # With the GIL held for the whole render the other thread could not count at all.
    assert after - before > 20000 * elapsed, (after - before, elapsed)


def test_concurrent_renders_from_two_threads():
    mesh = box_mesh(4)
    r = tetcast.Renderer(mesh)
    scene = box_scene(width=48, height=48, threads=1)
    del scene["mesh"]
    ref, _ = r.render(scene)
    results = [None] * 4

    def work(i):
        results[i] = (r.render(scene) if i % 2 else tetcast.render(scene, mesh=mesh))[0]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for img in results:
        assert np.array_equal(img, ref)

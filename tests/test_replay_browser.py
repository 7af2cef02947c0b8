"""The replay pages render in a real browser: headless Chromium draws the robot and
the animation plays (both the planar and the 3D biped's `animate` output).

Needs a Chromium or Chrome executable (Debian/Ubuntu: ``apt-get install -y
chromium``); the test skips, saying so, only when none is installed. WebGL runs
on Chromium's software rasteriser (SwiftShader), so no GPU or display is needed.
"""

import shutil
import subprocess

import matplotlib.image
import numpy as np
import pytest

from drake_lippfm.cli import main

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
)
#: Size of the frame each replay time is shown in [pixels].
FRAME = (640, 480)


def _browser() -> str:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip(
        "no headless browser: none of " + ", ".join(BROWSERS) + " is on PATH "
        "(install the distribution's 'chromium' package)"
    )


#: Appended to a copy of the page: once Meshcat has loaded the animation, pause
#: it and seek to REPLAY_TIME (the Animator's own controls), so the shot shows
#: that replay time however slowly the page loaded.
SEEK = """<script>
const seekTimer = setInterval(() => {
  const a = viewer.animator;
  if (a && a.actions.length > 0) {
    clearInterval(seekTimer);
    a.pause();
    a.seek(REPLAY_TIME);
    viewer.set_dirty();
  }
}, 20);
</script>
</body>"""


def _screenshots(browser, shots, folder) -> list[list[np.ndarray]]:
    """RGB [0, 255] screenshots of each page of ``shots`` (pairs of a page and its
    replay times [s]) showing its animation at each of its times: one browser run
    (a browser start costs seconds of waiting), each page once per time (a seeking
    copy) in its own ``FRAME``-sized frame, all side by side, and the shot cut back
    into one image per frame, grouped by page."""
    width, height = FRAME
    frames = []
    for i, (page, replay_times) in enumerate(shots):
        html = page.read_text()
        assert html.count("</body>") == 1
        for k, replay_time in enumerate(replay_times):
            seeking = folder / f"seek_{i}_{k}.html"
            seeking.write_text(
                html.replace("</body>", SEEK.replace("REPLAY_TIME", repr(replay_time)))
            )
            frames.append(
                f'<iframe src="{seeking.name}" style="position:absolute;top:0;'
                f'left:{len(frames) * width}px;width:{width}px;height:{height}px;border:0">'
                "</iframe>"
            )
    sheet = folder / "frames.html"
    sheet.write_text(
        '<!DOCTYPE html><html><body style="margin:0">' + "".join(frames) + "</body></html>"
    )
    shot = folder / "frames.png"
    subprocess.run(
        [
            browser,
            *FLAGS,
            f"--window-size={width * len(frames)},{height}",
            "--virtual-time-budget=3000",
            f"--screenshot={shot}",
            sheet.as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=180,
    )
    img = np.rint(matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    assert img.shape[:2] == (height, width * len(frames))
    out, k = [], 0
    for _, replay_times in shots:
        out.append(
            [img[:, (k + j) * width : (k + j + 1) * width] for j in range(len(replay_times))]
        )
        k += len(replay_times)
    return out


def _torso_pixels(img) -> np.ndarray:
    """Mask of the torso's blue (URDF rgba 0.25 0.40 0.75, shaded): blue well
    above red and green; the background and ground are grey."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b - r > 80) & (b - g > 50)


#: The `animate` runs whose replay pages are shot, and the replay times of each [s].
CASES = {
    "planar": (["--push", "650,0.1", "--duration", "1.2"], (0.0, 1.1)),
    "biped3d": (
        ["--model", "biped3d", "--push", "1500,0.1,0.2", "--direction", "180"],
        (0.0, 0.45),
    ),
    "biped3d-walk": (["--model", "biped3d", "--walk", "0.4", "--steps", "4"], (0.0, 2.0)),
}


@pytest.fixture(scope="module")
def screenshots(tmp_path_factory):
    """Each case's `animate` replay page (the command must succeed) shot at its
    replay times, all in one browser run: {case: [image at each time]}."""
    browser = _browser()
    shots = []
    for name, (argv, times) in CASES.items():
        out = tmp_path_factory.mktemp(name)
        assert main(["animate", *argv, "--duration", "1.2", "--out", str(out)]) == 0
        shots.append((out / "replay.html", times))
    images = _screenshots(browser, shots, tmp_path_factory.mktemp("frames"))
    return dict(zip(CASES, images, strict=True))


@pytest.mark.parametrize("case", list(CASES))
def test_replay_renders_the_robot_and_plays(screenshots, case):
    """The page is not blank (hundreds of colours), shows the robot's torso (its
    blue covers >= 300 pixels at both times), and the animation advances: the
    torso's image centroid moves by > 5 pixels between two replay times — the
    planar robot steps forward, the 3D one is knocked backwards (its run ends
    at the fall, ~0.5 s), and walking it is ~0.6 m further on after 2 s."""
    centroids = []
    for img in screenshots[case]:
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200  # not a blank page
        mask = _torso_pixels(img)
        assert mask.sum() >= 300
        ys, xs = np.nonzero(mask)
        centroids.append(np.array([xs.mean(), ys.mean()]))
    assert np.linalg.norm(centroids[1] - centroids[0]) > 5.0

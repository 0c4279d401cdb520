"""Video captions: the outline and the text of a label are one glyph run, in register.

Labels are drawn in red with a blue outline on a black frame, so each layer is read from its own
channel at any anti-aliasing coverage: red = the text, blue = the outline where the text does not cover it.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy import ndimage

from semnav.viz.text import draw_label

RED, BLUE = (255, 0, 0), (0, 0, 255)


def layers(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(text, outline) masks of a red-on-blue label on black."""
    return img[..., 0] > 20, img[..., 2] > 20


def bbox(mask: np.ndarray) -> tuple[int, int, int, int]:
    rows, cols = np.nonzero(mask)
    return int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max())


def old_label(img: np.ndarray, text: str, org: tuple[int, int], scale: float) -> None:
    """The caption as drawn before the fix: a thickness-2 outline pass under a thickness-1 text pass."""
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, BLUE, 2, cv2.LINE_AA)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, RED, 1, cv2.LINE_AA)


def registration_errors(img: np.ndarray, outline_px: int = 1) -> list[str]:
    """What is out of register: the outline must hug the text by exactly ``outline_px`` on every side."""
    text, outline = layers(img)
    errs = []
    tr0, tr1, tc0, tc1 = bbox(text)
    orr0, orr1, oc0, oc1 = bbox(outline | text)
    for name, d in (("top", tr0 - orr0), ("bottom", orr1 - tr1), ("left", tc0 - oc0), ("right", oc1 - tc1)):
        if d != outline_px:
            errs.append(f"outline extends {d} px beyond the text on the {name}, not {outline_px}")
    # every outline pixel lies within outline_px of a text pixel (no second, shifted copy of the glyphs)
    near = ndimage.binary_dilation(text, np.ones((2 * outline_px + 1,) * 2, bool))
    stray = int(np.count_nonzero(outline & ~near))
    if stray:
        errs.append(f"{stray} outline pixels farther than {outline_px} px from the text")
    return errs


@pytest.mark.parametrize("scale", [0.4, 0.46, 0.6, 0.84])
@pytest.mark.parametrize("text", ["step 5  find sofa", "step 123  find tv_monitor", "MOVE_FORWARD"])
def test_label_outline_is_in_register(text: str, scale: float) -> None:
    img = np.zeros((80, 420, 3), np.uint8)
    draw_label(img, text, (8, 40), scale, colour=RED, outline=BLUE)
    assert registration_errors(img) == []
    t, o = layers(img)
    assert t.sum() > 10 * len(text) * scale and o.sum() > t.sum() // 2  # both layers are drawn
    # the glyphs are those of cv2.putText at the same origin (the baseline start, (8, 40))
    ref = np.zeros((80, 420), np.uint8)
    cv2.putText(ref, text, (8, 40), cv2.FONT_HERSHEY_SIMPLEX, scale, 255, 1, cv2.LINE_AA)
    assert bbox(t) == bbox(ref > 20)


def test_the_old_caption_fails_the_check() -> None:
    """The check catches the bug it is for: the thick pass drifts right along the string."""
    img = np.zeros((80, 420, 3), np.uint8)
    old_label(img, "step 5  find sofa", (8, 40), 0.46)
    errs = registration_errors(img)
    # the drift shows as outline pixels far from the text; which side it lands on varies with OpenCV's version
    assert any("farther" in e for e in errs), errs


def test_wider_outline_and_clipping_at_the_edge() -> None:
    img = np.zeros((80, 420, 3), np.uint8)
    draw_label(img, "find sofa", (8, 40), 0.6, colour=RED, outline=BLUE, outline_px=2)
    assert registration_errors(img, outline_px=2) == []
    img = np.zeros((30, 40, 3), np.uint8)
    draw_label(img, "a long caption past the edge", (30, 5), 0.6, colour=RED, outline=BLUE)  # off right and top
    assert img.shape == (30, 40, 3) and img[..., 0].any()
    blank = np.zeros((30, 40, 3), np.uint8)
    draw_label(blank, "", (5, 20), 0.6)
    assert not blank.any()


def test_video_caption_is_the_label_and_leaves_the_observation_alone() -> None:
    from tests.houses import two_room_house

    from semnav.datatypes import Mode, Pose2D, StepRecord
    from semnav.viz.topdown import EpisodeTopDown, TopDownCanvas
    from semnav.viz.video import EpisodeVideoRecorder, VideoWriter

    canvas = TopDownCanvas(two_room_house(), px_per_m=20.0, labels=False)
    td = EpisodeTopDown(canvas, two_room_house(), "sofa", (2.0, 2.0), 0.0)
    rec = EpisodeVideoRecorder(td, VideoWriter("/nonexistent/never-written.mp4"), panel_height=120, target="sofa")
    rgb = np.full((120, 160, 3), 128, np.uint8)  # the panel height: no resize, the frame could alias it
    frame = rec.compose(rgb, {"steps": 5, "pose": Pose2D(2.0, 2.0, 0.0)}, None, StepRecord(Mode.EXPLORE))
    assert (rgb == 128).all()
    expected = np.full((120, 160, 3), 128, np.uint8)
    scale = 0.4  # max(0.4, panel_height / 800)
    draw_label(expected, "step 5  find sofa", (8, int(24 * scale / 0.6)), scale)
    assert np.array_equal(frame[:, :160], expected)

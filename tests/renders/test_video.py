"""Videos: MP4 and GIF read back with the expected frames, size and timing."""

from __future__ import annotations

import imageio.v2 as imageio
import imageio.v3 as iio
import pytest

from renders.gl import RenderError
from renders.video import frame_stride, save_video


@pytest.mark.parametrize("episode_name", ["solved", "collided"])
def test_video_reads_back(obj, episode_name, request, tmp_path):
    episode = request.getfixturevalue(episode_name)
    mp4, gif = save_video(obj.model, episode, tmp_path / "e.mp4", tmp_path / "e.gif",
                          width=96, height=64)
    n_frames = len(range(0, len(episode.qpos), 2))  # 50 fps of 0.01 s states
    reader = imageio.get_reader(mp4, format="FFMPEG")
    try:
        assert reader.count_frames() == n_frames
        meta = reader.get_meta_data()
        assert meta["fps"] == pytest.approx(50.0)
        assert meta["codec"] == "h264"
        assert reader.get_data(0).shape == (64, 96, 3)
    finally:
        reader.close()
    frames = iio.imread(gif, index=None)
    assert frames.shape[0] == len(range(0, n_frames, 2)) and frames.shape[1:3] == (32, 48)
    assert iio.immeta(gif, index=0)["duration"] == 40  # ms: 25 fps, real time
    assert gif.stat().st_size < 300_000


def test_video_frames_move(obj, solved, tmp_path):
    (mp4,) = save_video(obj.model, solved, tmp_path / "m.mp4", width=64, height=64, fps=10)
    frames = iio.imread(mp4, index=None)
    assert len(frames) == len(range(0, len(solved.qpos), 10))
    assert abs(frames[0].astype(int) - frames[-1]).mean() > 1  # the arm moved


def test_bad_video_settings(obj, solved, tmp_path):
    assert frame_stride(0.01, 100) == 1 and frame_stride(0.01, 25) == 4
    with pytest.raises(RenderError, match="fps"):
        save_video(obj.model, solved, tmp_path / "x.mp4", width=64, height=64, fps=30)
    with pytest.raises(RenderError, match="even"):
        save_video(obj.model, solved, tmp_path / "x.mp4", width=65, height=64)

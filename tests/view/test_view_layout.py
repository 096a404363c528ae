# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The viewer sizes its views from the nodes' layouts: a state request computes no pixel
(compute counts and the caches say so), and each view's layout is what its image turns out
to be. Windows are checked against the file's header read by OpenImageIO directly."""

import OpenImageIO as oiio

import idmatte
from idmatte import nodes
from idmatte.view.session import VIEWS, Frames, Session


def session_nodes(s):
    return [s.source, s.keyer, s.keyable, s.preview, s.exposure, s.cdl]


def test_state_and_layouts_compute_no_pixel(demo_exr):
    s = Session(Frames(demo_exr))
    s.set_list("bunny1:*")
    nodes.clear_cache()
    idmatte.clear_cache()
    state = s.state()
    assert [n.compute_count for n in session_nodes(s)] == [0] * 6
    assert nodes.cache_stats()["entries"] == 0
    spec = oiio.ImageInput.open(str(demo_exr)).spec()
    assert idmatte.cache_stats()["bytes"] < spec.width * spec.height * 4  # no ranks decoded
    assert state["display_window"] == [spec.full_x, spec.full_y, spec.full_x + spec.full_width,
                                       spec.full_y + spec.full_height]
    assert state["data_window"] == [spec.x, spec.y, spec.x + spec.width, spec.y + spec.height]
    assert sorted(state["layouts"]) == sorted(VIEWS)


def test_each_view_layout_is_its_image(demo_exr):
    s = Session(Frames(demo_exr))
    s.set_list("bunny1:*")
    for view, lay in s.layouts().items():
        spec = s._view_node(view).evaluate_imagebuf().spec()
        assert lay["data_window"] == (spec.x, spec.y, spec.x + spec.width,
                                      spec.y + spec.height), view
        assert lay["display_window"] == (spec.full_x, spec.full_y, spec.full_x + spec.full_width,
                                         spec.full_y + spec.full_height), view
        assert lay["channels"] == list(spec.channelnames), view

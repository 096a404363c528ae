# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The browser viewer in a real headless Chromium: eyedropper picks, Shift-click removal, pasted
lists with wildcards, the frame slider, grading, saving, and the names tree and search on a
250,000-name manifest, each checked against the reference decoder's ground truth
(tests/support/idmatte_reference.py), never against the viewer itself."""

import base64
import fnmatch
import json
import time

import numpy as np
import pytest
from conftest import (ARTIFACTS, CITY_DISCS, CITY_NAMES, SEQUENCE_FRAMES, Truth, decode_png,
                      to_8bit)
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

import idmatte_reference as ref

# Pixels well inside demo.json's objects (examples/demo.json): a bunny1 body and head pixel,
# bunny2's body, and the sky.
BODY = (110, 195)
HEAD = (160, 140)
BUNNY2 = (290, 205)
SKY = (40, 40)


class Page:
    def __init__(self, driver, server):
        self.d = driver
        self.server = server
        driver.get(server.url)
        self.wait_quiet()

    def js(self, script, *args):
        return self.d.execute_script(script, *args)

    def wait(self, cond, what, timeout=30):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = cond()
            if value:
                return value
            time.sleep(0.02)
        raise AssertionError(f"timed out waiting for {what}; status: "
                             f"{self.d.find_element(By.ID, 'status').text!r}")

    def wait_quiet(self, view=None):
        """Until no request is in flight and the image shows the server's current state."""
        def quiet():
            busy, shown, current, v = self.js(
                "const i = document.getElementById('image');"
                "return [document.body.dataset.busy, i.dataset.version,"
                "        document.body.dataset.version, i.dataset.view];")
            return busy == "0" and shown is not None and shown == current and \
                (view is None or v == view)
        self.wait(quiet, f"the page to settle (view {view})")

    @property
    def image(self):
        return self.d.find_element(By.ID, "image")

    def show(self, view):
        self.d.find_element(By.CSS_SELECTOR, f'#views button[data-view="{view}"]').click()
        self.wait_quiet(view)

    def _at(self, x, y):
        """The viewport point (integer CSS pixels) at the centre of image pixel (x, y)."""
        w, h = self.server_size
        r = self.image.rect
        return (round(r["x"] + (x + 0.5) * r["width"] / w),
                round(r["y"] + (y + 0.5) * r["height"] / h))

    @property
    def server_size(self):
        x0, y0, x1, y1 = self.server.json("/api/state")["data_window"]
        return x1 - x0, y1 - y0

    def hover(self, x, y):
        chain = ActionBuilder(self.d)
        chain.pointer_action.move_to_location(*self._at(x, y))
        chain.perform()
        self.wait(lambda: self.d.find_element(By.ID, "pixel").text == f"({x}, {y})",
                  f"the readout of ({x}, {y})")
        self.wait_quiet()

    def click(self, x, y, shift=False):
        before = self.js("return document.body.dataset.version")
        self.hover(x, y)   # also checks the page maps the cursor to this pixel
        chain = ActionChains(self.d)
        if shift:
            chain.key_down(Keys.SHIFT).click().key_up(Keys.SHIFT)
        else:
            chain.click()
        chain.perform()
        self.wait(lambda: self.js("return document.body.dataset.version") != before,
                  "the pick to answer")
        self.wait_quiet()

    @property
    def list_text(self):
        return self.d.find_element(By.ID, "list").get_attribute("value")

    def paste_list(self, text):
        box = self.d.find_element(By.ID, "list")
        box.clear()
        # Pasting as a user does: the whole text lands at once (an input event), then focus
        # leaves the box.
        self.js("const b = arguments[0]; b.value = arguments[1];"
                "b.dispatchEvent(new Event('input', {bubbles: true}));", box, text)
        self.wait(lambda: self.server.json("/api/state")["list"] == text, "the pasted list")
        self.wait_quiet()

    def shown_pixels(self):
        """The pixels of the <img> the page shows, read back through a canvas, uint8."""
        data_url = self.js(
            "const i = document.getElementById('image');"
            "const c = document.createElement('canvas');"
            "c.width = i.naturalWidth; c.height = i.naturalHeight;"
            "const g = c.getContext('2d'); g.drawImage(i, 0, 0);"
            "return c.toDataURL('image/png');")
        return decode_png(base64.b64decode(data_url.split(",", 1)[1]))

    def hover_rows(self):
        return [tuple(td.text for td in tr.find_elements(By.TAG_NAME, "td"))
                for tr in self.d.find_elements(By.CSS_SELECTOR, "#hover tbody tr")]


def assert_matte(got, truth_matte, what):
    """8-bit matte from the page == the reference's float matte rounded (±1 for rounding)."""
    want = to_8bit(truth_matte)
    assert got.shape == want.shape, what
    diff = np.abs(got.astype(np.int32) - want)
    assert diff.max() <= 1, f"{what}: {int((diff > 1).sum())} pixels differ, max {diff.max()}"
    assert (want > 0).sum() > 100, f"{what}: the truth matte is (nearly) empty: a weak test"


@pytest.fixture
def demo_page(chromium, start_server, demo_exr):
    server = start_server(demo_exr)
    return Page(chromium, server)


def test_click_adds_the_object_under_the_cursor(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    page.show("matte")
    assert page.list_text == ""
    page.click(*BODY)
    body = truth.top_name(*BODY)
    assert body == "bunny1:body"  # the scene's layout, so the pixel choice is meaningful
    assert page.list_text == body
    matte = page.server.matte()
    assert_matte(matte, truth.matte([body]), "after one click")
    # What the page shows is that matte (read back from the <img> through a canvas).
    assert np.array_equal(page.shown_pixels()[..., 0], matte)

    page.click(*HEAD)
    head = truth.top_name(*HEAD)
    assert page.list_text == f"{body}, {head}"
    assert_matte(page.server.matte(), truth.matte([body, head]), "after two clicks")


def test_cursor_readout_names_the_ranked_ids(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    # An edge pixel of bunny1's body against the sky: several ids with partial coverage.
    L = truth.layer
    x, y = next((x, 150) for x in range(60, 200)
                if (L.coverage[150, x] > 0.05).sum() >= 2 and L.ids[150, x, 0] != 0)
    page.hover(x, y)
    want = [(truth.names.get(int(i), f"<{int(i):08x}>") if int(i) else "(background)",
             f"{float(c):.3f}")
            for i, c in zip(L.ids[y, x], L.coverage[y, x]) if not (int(i) == 0 and c == 0)]
    assert page.hover_rows() == want
    assert len(want) >= 2


def test_shift_click_and_remove_mode_remove(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    page.show("matte")
    for p in (BODY, HEAD, BUNNY2):
        page.click(*p)
    names = [truth.top_name(*p) for p in (BODY, HEAD, BUNNY2)]
    assert page.list_text == ", ".join(names)
    page.click(*HEAD, shift=True)
    assert page.list_text == f"{names[0]}, {names[2]}"
    assert_matte(page.server.matte(), truth.matte([names[0], names[2]]), "after Shift-click")
    # The remove mode removes with a plain click; Shift then adds.
    page.d.find_element(By.ID, "remove-mode").click()
    page.click(*BODY)
    assert page.list_text == names[2]
    page.click(*HEAD, shift=True)
    assert page.list_text == f"{names[2]}, {names[1]}"
    assert_matte(page.server.matte(), truth.matte([names[2], names[1]]), "remove mode")


def test_pasted_list_with_wildcards(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    page.show("matte")
    text = 'bunny2:*, flower:petal[13], "set:sky"'
    page.paste_list(text)
    names = [n for n in truth.manifest
             if fnmatch.fnmatchcase(n, "bunny2:*") or fnmatch.fnmatchcase(n, "flower:petal[13]")
             or n == "set:sky"]
    assert len(names) == 5 + 2 + 1
    assert_matte(page.server.matte(), truth.matte(names), "pasted list")
    # A click then appends to the pasted list (the eyedropper edits the same list, printed
    # back as FORMAT.md says: entries without space, comma, quote or backslash go bare).
    page.click(*BODY)
    assert page.list_text == "bunny2:*, flower:petal[13], set:sky, bunny1:body"
    # An entry matching nothing is reported, a broken list is refused and shown as such.
    page.paste_list("nothing*")
    assert "nothing*" in page.d.find_element(By.ID, "unmatched").text
    assert page.server.matte().max() == 0


def test_a_state_arriving_while_a_paste_waits_keeps_the_pasted_text(demo_page, demo_exr):
    """A state that lands between a paste and its (debounced) send, as a view change or a hover
    does on a slow machine, must not put the old list back into the box (the paste was then
    lost, and the list the server got was the old one)."""
    page, truth = demo_page, Truth(demo_exr)
    page.show("matte")
    box = page.d.find_element(By.ID, "list")
    page.js("const b = arguments[0]; b.value = 'set:sky';"
            "b.dispatchEvent(new Event('input', {bubbles: true}));"
            "apply(Object.assign({}, state, {list: ''}));", box)  # the stale state, at once
    assert box.get_attribute("value") == "set:sky"
    page.wait(lambda: page.server.json("/api/state")["list"] == "set:sky", "the pasted list")
    page.wait_quiet()
    assert_matte(page.server.matte(), truth.matte(["set:sky"]), "pasted list")


def test_a_refused_list_stays_marked_until_a_layer_change_replaces_it(demo_page):
    """A list the server refuses stays in the box, marked, while other states arrive; a layer
    change shows the list that is keyed (it used to leave the refused text, unmarked)."""
    from selenium.webdriver.support.select import Select
    page = demo_page
    page.paste_list("bunny1:*")
    box = page.d.find_element(By.ID, "list")
    page.js("const b = arguments[0]; b.value = '\"unclosed';"   # pasted, as a user does
            "b.dispatchEvent(new Event('input', {bubbles: true}));", box)
    page.wait(lambda: "bad" in box.get_attribute("class"), "the refusal")
    page.wait_quiet()
    page.js("api('/api/state').then(apply);")  # a state arrives: the text and its mark stay
    page.wait_quiet()
    assert box.get_attribute("value") == '"unclosed' and "bad" in box.get_attribute("class")
    Select(page.d.find_element(By.ID, "layer")).select_by_visible_text("CryptoMaterial")
    page.wait(lambda: page.js("return state.layer") == "CryptoMaterial", "the layer change")
    page.wait_quiet()
    assert box.get_attribute("value") == "bunny1:*"
    assert "bad" not in box.get_attribute("class")


def test_views_layers_and_grade(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    page.click(*BODY)
    # Each view is an image of the frame's size; keyable and preview differ from the matte.
    shown = {}
    for view in ("keyable", "preview", "matte"):
        page.show(view)
        shown[view] = page.shown_pixels()[..., :3].astype(np.int32)
        assert shown[view].shape[:2] == (270, 480)
    assert not np.array_equal(shown["keyable"], shown["preview"])
    # The layer chooser: the material layer picks the material under the cursor.
    page.show("matte")
    from selenium.webdriver.support.select import Select
    Select(page.d.find_element(By.ID, "layer")).select_by_visible_text("CryptoMaterial")
    page.wait(lambda: page.server.json("/api/state")["layer"] == "CryptoMaterial", "layer")
    page.wait_quiet()
    page.paste_list("")
    page.click(*BODY)
    material = Truth(demo_exr, "CryptoMaterial")
    assert page.list_text == material.top_name(*BODY) == "fur"
    assert_matte(page.server.matte(), material.matte(["fur"]), "material layer")

    # Grading inside the matte: exposure up changes the beauty inside the matte only.
    page.show("beauty")
    before = decode_png(page.server.request("/api/image?view=beauty&format=png")[2])[..., :3]
    slider = page.d.find_element(By.ID, "g-exposure")
    page.js("arguments[0].value = 1.5; arguments[0].dispatchEvent(new Event('input'));", slider)
    page.wait(lambda: page.server.json("/api/state")["grade"]["exposure"] == 1.5, "grade")
    page.wait_quiet("beauty")
    after = decode_png(page.server.request("/api/image?view=beauty&format=png")[2])[..., :3]
    m = material.matte(["fur"])
    outside, inside = m == 0, (m >= 1) & (before.max(axis=2) < 200)
    assert inside.sum() > 1000
    assert np.array_equal(after[outside], before[outside])
    assert (after[inside].astype(int) - before[inside] > 10).all()
    # Before/after toggle shows the ungraded image again.
    page.d.find_element(By.ID, "before").click()
    page.wait(lambda: page.server.json("/api/state")["before"], "before")
    page.wait_quiet("beauty")
    again = decode_png(page.server.request("/api/image?view=beauty&format=png")[2])[..., :3]
    assert np.array_equal(again, before)


def test_save_matte_and_graded_into_save_dir_only(demo_page, demo_exr):
    page, truth = demo_page, Truth(demo_exr)
    page.click(*BODY)
    name = page.d.find_element(By.ID, "matte-name")
    name.clear()
    name.send_keys("bunny_body.exr")
    page.d.find_element(By.ID, "save-matte").click()
    saved = page.server.save_dir / "bunny_body.exr"
    page.wait(lambda: "saved" in page.d.find_element(By.ID, "status").text, "the save")
    pixels, spec = ref.read_image(saved)
    want = truth.matte([truth.top_name(*BODY)])
    np.testing.assert_array_equal(pixels[..., 0], want)
    page.d.find_element(By.ID, "save-graded").click()
    page.wait(lambda: (page.server.save_dir / "graded.png").is_file(), "the graded PNG")
    # A name with a path in it is refused, and nothing is written anywhere else.
    name.clear()
    name.send_keys("../escape.exr")
    page.d.find_element(By.ID, "save-matte").click()
    page.wait(lambda: "bare file name" in page.d.find_element(By.ID, "status").text, "refusal")
    assert sorted(p.name for p in page.server.save_dir.iterdir()) == ["bunny_body.exr",
                                                                      "graded.png"]
    assert not (page.server.save_dir.parent / "escape.exr").exists()


def test_frame_slider(chromium, start_server, sequence_pattern):
    server = start_server(sequence_pattern, "--frames", "1-3")
    page = Page(chromium, server)
    page.show("matte")
    assert page.d.find_element(By.ID, "frame-box").is_displayed()
    page.paste_list("mover")
    paths = {f: sequence_pattern.replace("####", f"{f:04d}") for f in SEQUENCE_FRAMES}
    assert_matte(server.matte(), Truth(paths[1]).matte(["mover"]), "frame 1")
    slider = page.d.find_element(By.ID, "frame")
    for f in (2, 3):
        slider.send_keys(Keys.ARROW_RIGHT)
        page.wait(lambda: server.json("/api/state")["frame"] == f, f"frame {f}")
        page.wait_quiet("matte")
        assert page.d.find_element(By.ID, "frame-number").text == str(f)
        matte = server.matte()
        assert_matte(matte, Truth(paths[f]).matte(["mover"]), f"frame {f}")
        assert np.array_equal(page.shown_pixels()[..., 0], matte)
    # The pick on the new frame finds the mover where it is on that frame (x = 20 + 40 * 3).
    page.paste_list("")
    page.click(140, 30)
    assert page.list_text == "mover"


def test_screenshot_artifact(demo_page):
    page = demo_page
    page.show("preview")
    for p in (BODY, HEAD):
        page.click(*p)
    page.hover(*BUNNY2)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    out = ARTIFACTS / "view.png"
    assert page.d.save_screenshot(str(out))
    assert out.stat().st_size > 10000


class Names:
    """The names panel of a Page: the rows the page holds (all of them, `rows`) and the few it
    draws (the virtualised box)."""

    def __init__(self, page):
        self.page = page

    def rows(self):
        return self.page.js("return rows.map((r) => r.node ? [r.depth, r.node.path] :"
                            " r.more ? [r.depth, 'more'] : [r.depth, r.result.name]);")

    def drawn(self):
        return self.page.d.find_elements(By.CSS_SELECTOR, "#names-rows .name-row")

    def scroll_to(self, index):
        self.page.js("const b = document.getElementById('names');"
                     "b.scrollTop = Math.max(0, arguments[0] * 20 - 60);"
                     "b.dispatchEvent(new Event('scroll'));", index)

    def row(self, index):
        """The drawn element of row `index`, scrolled into the box first."""
        self.scroll_to(index)
        (el,) = [e for e in self.drawn() if e.get_attribute("data-index") == str(index)]
        return el

    def click(self, index, part=".label", shift=False):
        before = self.page.js("return document.body.dataset.version")
        el = self.row(index).find_element(By.CSS_SELECTOR, part) if part else self.row(index)
        chain = ActionChains(self.page.d)
        if shift:
            chain.key_down(Keys.SHIFT).click(el).key_up(Keys.SHIFT)
        else:
            chain.click(el)
        chain.perform()
        if part == ".label":
            self.page.wait(lambda: self.page.js("return document.body.dataset.version") != before,
                           "the list edit")
        self.page.wait_quiet()

    def search(self, text):
        """Types `text` into the search box, one key at a time as a user does, and waits for
        its answer; "" clears the box."""
        box = self.page.d.find_element(By.ID, "name-search")
        self.page.js("arguments[0].value = '';"
                     "arguments[0].dispatchEvent(new Event('input'));", box)
        if text:
            box.send_keys(text)
            self.page.wait(lambda: self.page.js(
                "return document.getElementById('names').dataset.query") == text,
                f"search {text!r}")
        self.page.wait_quiet()
        return self.page.d.find_element(By.ID, "names-note").text


def test_names_tree_and_search_on_250000_names(chromium, start_server, city_exr):
    """Issue 22: the names panel on a 250,000-name manifest. The page gets one tree level at a
    time and draws only the rows in view; a click on a group keys its names, Shift-click
    removes them; a search finds names by text or pattern. Mattes against the reference."""
    truth = Truth(city_exr)
    present = set(np.unique(truth.layer.ids).tolist())
    visible = sorted(n for n, i in truth.manifest.items() if i in present)
    assert len(visible) == CITY_DISCS
    server = start_server(city_exr)
    started = time.monotonic()
    page = Page(chromium, server)
    page.wait(lambda: page.js("return document.getElementById('names').dataset.ready"),
              "the names tree")
    loaded = time.monotonic() - started
    names = Names(page)
    assert page.d.find_element(By.ID, "names-count").text == f"{CITY_NAMES:,} names"
    # The one top group is open: its 250 blocks are the rows under it.
    rows = names.rows()
    assert rows[0] == [0, "/city"] and len(rows) == 251
    assert rows[1:] == [[1, "/city/block_%04d" % b] for b in range(250)]

    # Open block_0003: the first page of its 1,000 props, then the rest.
    names.click(4, part=".toggle")
    page.wait(lambda: len(names.rows()) == 251 + 500 + 1, "the first page of block_0003")
    assert names.rows()[5] == [2, "/city/block_0003/prop_000"]
    names.click(4 + 500 + 1, part=None)  # the "more" row
    page.wait(lambda: len(names.rows()) == 251 + 1000, "the whole of block_0003")
    assert names.rows()[4 + 1000] == [2, "/city/block_0003/prop_999"]
    assert len(names.drawn()) < 40   # virtualised: 1,251 rows, a box of them drawn

    # A click keys the group; the matte is the reference's matte of its visible names.
    names.click(4)
    assert page.list_text == "/city/block_0003/*"
    under = [n for n in visible if n.startswith("/city/block_0003/")]
    assert_matte(page.server.matte(), truth.matte(under), "block_0003 from the tree")
    assert "sel" in names.row(4).get_attribute("class")
    names.click(5 + 2)   # a prop inside it: a group of one name
    assert page.list_text == "/city/block_0003/*, /city/block_0003/prop_002/*"
    names.click(4, shift=True)
    assert page.list_text == "/city/block_0003/prop_002/*"
    names.click(5 + 2, shift=True)
    assert page.list_text == ""

    # Search: text anywhere (ignoring case), the first 200 shown; a pattern, exactly.
    note = names.search("PROP_017")
    assert note.startswith("200 of 250 matches")
    assert [r[1] for r in names.rows()] == sorted(n for n in truth.manifest if "prop_017" in n)[:200]
    text_ms = int(page.js("return document.getElementById('names').dataset.searchMs"))
    pattern = "/city/block_000[12]/prop_00?/geo"
    assert names.search(pattern) == "20 matches"
    pattern_ms = int(page.js("return document.getElementById('names').dataset.searchMs"))
    found = [r[1] for r in names.rows()]
    assert found == sorted(n for n in truth.manifest if fnmatch.fnmatchcase(n, pattern))
    names.click(0)
    assert page.list_text == found[0]
    assert_matte(page.server.matte(), truth.matte([found[0]]), "a found name")
    names.search("")
    assert len(names.rows()) == 251 + 1000   # back to the tree, as it was left

    # For the record (bench/bench_view.py --names measures these against issue 22's goals).
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "view_names.json").write_text(json.dumps(
        {"names": CITY_NAMES, "page_load_s": loaded, "text_search_ms": text_ms,
         "pattern_search_ms": pattern_ms}))

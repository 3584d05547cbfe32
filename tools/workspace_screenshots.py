"""The README's Mesh workspace screenshots, taken of the real window on an X server.

    Xvfb :14 -screen 0 1280x800x24 &
    DISPLAY=:14 QT_QPA_PLATFORM=xcb python tools/workspace_screenshots.py resources/workspace-hole-1280.png hole 0
    DISPLAY=:14 QT_QPA_PLATFORM=xcb python tools/workspace_screenshots.py resources/workspace-hole-level3-1280.png hole 3
    DISPLAY=:14 QT_QPA_PLATFORM=xcb python tools/workspace_screenshots.py resources/refine-lshape-1280.png refine 2

``hole M``: the hole sample at level M; ``refine TAB``: the L-shape after five local steps towards
its re-entrant corner (circles of radius 0.3 · 0.45^k), scikit-fem's RGB beside, tab TAB shown.
The screen is grabbed whole (ImageMagick's ``import``), as a user sees it.
"""

import subprocess
import sys

from fourtle.gui.launch import application, build_window
from fourtle.gui.worker import wait_for


def main(out: str, what: str, arg: int) -> None:
    app = application([])
    win = build_window()
    scr = app.primaryScreen().availableGeometry()
    win.resize(scr.width(), scr.height())
    win.move(0, 0)
    win.show()
    for _ in range(5):
        app.processEvents()
    ws = win.mesh_workspace
    win.mesh_actions.open_sample("hole" if what == "hole" else "lshape")
    assert wait_for(lambda: not ws.busy and ws.mesh is not None, 60000)
    wait_for(lambda: False, 500)
    if what == "refine":
        ws.alt_box.setChecked(True)
        assert wait_for(lambda: not ws.busy and ws.state.alt is not None, 60000)
        r = 0.3
        ws.criterion_box.setCurrentIndex(ws.criterion_box.findData("circle"))
        for k in range(5):
            for e, v in zip(ws.criterion_fields["circle"], ("0", "0", f"{r:g}")):
                e.setText(v)
            ws.mark_by_criterion()
            ws.refine_marked()
            assert wait_for(lambda k=k: not ws.busy and ws.step == k + 1, 120000)
            r *= 0.45
        ws.tabs.setCurrentIndex(arg)
    else:
        ws.set_level(arg)
        assert wait_for(lambda: not ws.busy and ws.shown_level == arg, 60000)
    wait_for(lambda: False, 800)
    subprocess.run(["import", "-window", "root", out], check=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))

"""The Mesh workspace's "Certificate" tab (a shared panel of the frame, which the workspace view shows): every shape any local (Rivara) refinement of the mesh
can make (:mod:`fourtle.core.certificate`), computed in the worker with a progress bar and Cancel.

The certificate belongs to the mesh **as opened**: the closure of its element shapes holds every
shape of every locally refined mesh made from it, so after local refinement steps it still holds
(the refined mesh's shapes are in it) and it is kept, not recomputed; the panel says so.  Its two
colour modes colour each element of the mesh shown by the values of the opened element it lies
in (its own closure is part of that element's, so the values bound it too).

It is computed when the tab is shown, a certificate colour mode is chosen, or "Certify" is
pressed; the growth (new classes per cut depth) is a small bar plot with its numbers in the text.
"""

from __future__ import annotations

import contextlib
import gc
import os
import threading

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtWidgets

from ..core.certificate import DEFAULT_CAP, certify_mesh  # noqa: F401 - certify_mesh looked up at job time
from ..core.mesh_analysis import analyze_mesh
from ..io.mesh_read import grouped
from .items import plain_plot
from .worker import BackgroundJob, while_alive

#: (key, combo text, caption text) of the two certificate colour modes of the workspace
CERT_MODES = (
    ("cert_classes", "Closure size (certificate)",
     "the number of shapes any local refinement can make from it (its closure's classes)"),
    ("cert_angle_deg", "Certified smallest angle (certificate)",
     "the smallest angle any local refinement can make in it, certified (°)"),
)
#: the colour bar's label of each certificate mode: it names the quantity
CERT_BAR_LABELS = {"cert_classes": "closure size (classes)", "cert_angle_deg": "certified smallest angle (°)"}
CERT_KEYS = tuple(k for k, _, _ in CERT_MODES)

#: the tooltips of the panel's numbers: what each one means
TIPS = {
    "classes": "The number of classes (shapes up to similarity) in the closure of the mesh's element shapes under "
               "the pieces of Rivara's local algorithm (longest-edge bisection halves, corner triangles, the 4T-LE "
               "child class): every shape any local refinement of this mesh can ever make, whatever is marked and "
               "however often. Exact (integers).",
    "certified": "The smallest angle over the closure: no local refinement of this mesh, whatever is marked and "
                 "however often, makes an angle smaller; and some element's refinements reach it. (When the "
                 "closure was stopped by the cap it is only the smallest found so far, not a bound.)",
    "initial": "α₀: the smallest angle of the mesh as opened.",
    "rs": "Rosenberg–Stenger (1975): longest-edge bisection keeps every angle at least α₀/2. The certified angle "
          "is this mesh's own bound, usually much better.",
    "uniform": "The worst smallest angle in the limit of uniform 4T-LE refinement of the whole mesh (the mesh "
               "report's limit, Corollary 11): what uniform refinement leaves; local refinement also makes "
               "bisection halves, hence a certified angle at or below it.",
    "growth": "New classes found at each cut depth of the closure's breadth-first search (depth 0: the mesh's own "
              "distinct shapes). It stops when the closure is closed.",
    "applies": "The certificate belongs to the mesh as opened. Every local refinement step cuts elements into "
               "shapes of the closure, so it holds for every refined mesh made from it: it is kept after steps, "
               "not recomputed.",
    "cap": "Stop the closure at this many classes (then it says \"not closed within N\" with the growth so far).",
}


def certificate_values(cert, key: str, initial=None) -> np.ndarray:
    """Per element of a mesh, certificate ``cert``'s value for colour mode ``key``: its closure's
    classes (``cert_classes``) or certified smallest angle (``cert_angle_deg``); ``initial[e]``
    (when given) is the element of the certified mesh that element ``e`` lies in."""
    per_shape = np.asarray(cert.shape_classes if key == "cert_classes" else cert.shape_smallest_deg,
                           dtype=np.int64 if key == "cert_classes" else np.float64)
    per = per_shape[np.asarray(cert.element_shape, dtype=np.int64)]
    return per if initial is None else per[np.asarray(initial, dtype=np.int64)]


_gc_lock = threading.Lock()
_gc_holders = [0, False]  # jobs inside :func:`_no_cyclic_gc`, and whether the collector was on before


@contextlib.contextmanager
def _no_cyclic_gc():
    """Python's cyclic garbage collector off while a certificate is computed.

    The closure allocates hundreds of thousands of tuples; each full collection then walks every
    object of the process (the workspace's report of a large mesh among them) holding the GIL: with
    a 50 000-element mesh open the window froze for up to a second at a time.  Reference counting
    still frees everything the search drops; the collector is back on when the last job ends."""
    with _gc_lock:
        if _gc_holders[0] == 0:
            _gc_holders[1] = gc.isenabled()
            gc.disable()
        _gc_holders[0] += 1
    try:
        yield
    finally:
        with _gc_lock:
            _gc_holders[0] -= 1
            if _gc_holders[0] == 0 and _gc_holders[1]:
                gc.enable()


class CertificatePanel(QtWidgets.QWidget):
    """The certificate of the workspace's mesh (as opened), its numbers and its growth.

    Signals: ``ready()`` when a certificate is computed (the workspace recolours), ``message(text)``."""

    ready = QtCore.Signal()
    message = QtCore.Signal(str)

    def __init__(self, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.state = None  # the workspace's MeshState shown
        self.session: int | None = None  # the session (mesh opened) the certificate belongs to
        self.certificate = None
        self.uniform_limit_deg: float | None = None
        self.status = "none"  # none | running | done | cancelled | failed
        self._job: BackgroundJob | None = None
        self._build()
        self._show()

    # ---------------------------------------------------------------- construction
    def _build(self) -> None:
        h = QtWidgets.QHBoxLayout(self)
        h.setContentsMargins(2, 2, 2, 0)
        h.setSpacing(6)
        left = QtWidgets.QVBoxLayout()
        left.setSpacing(2)
        grid = QtWidgets.QGridLayout()
        grid.setHorizontalSpacing(6)
        grid.setVerticalSpacing(1)
        self.labels: dict[str, QtWidgets.QLabel] = {}
        rows = (("classes", "Shapes (closure):"), ("certified", "Certified smallest angle:"),
                ("initial", "Mesh's smallest angle α₀:"), ("rs", "Rosenberg–Stenger α₀/2:"),
                ("uniform", "Uniform 4T-LE limit:"), ("growth", "Growth per depth:"))
        for i, (key, text) in enumerate(rows):
            name = QtWidgets.QLabel(text)
            name.setToolTip(TIPS[key])
            value = QtWidgets.QLabel("—")
            value.setObjectName(f"certificate_{key}")
            value.setToolTip(TIPS[key])
            value.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
            value.setWordWrap(True)  # the dock may be narrow: the numbers wrap, never cut
            grid.addWidget(name, i, 0, QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignTop)
            grid.addWidget(value, i, 1)
            self.labels[key] = value
        grid.setColumnStretch(1, 1)
        left.addLayout(grid)
        self.applies = QtWidgets.QLabel("")
        self.applies.setObjectName("certificateApplies")
        self.applies.setWordWrap(True)
        self.applies.setToolTip(TIPS["applies"])
        left.addWidget(self.applies)
        row = QtWidgets.QHBoxLayout()
        row.setSpacing(3)
        cap_label = QtWidgets.QLabel("Cap:")
        cap_label.setToolTip(TIPS["cap"])
        row.addWidget(cap_label)
        self.cap_box = QtWidgets.QSpinBox()
        self.cap_box.setObjectName("certificateCap")
        self.cap_box.setRange(1, 10**9)
        self.cap_box.setValue(DEFAULT_CAP)
        self.cap_box.setGroupSeparatorShown(True)
        self.cap_box.setToolTip(TIPS["cap"])
        row.addWidget(self.cap_box)
        self.certify_button = QtWidgets.QPushButton("Certify")
        self.certify_button.setObjectName("certificateRun")
        self.certify_button.setToolTip("Compute the certificate of the mesh as opened (again, with this cap)")
        self.certify_button.clicked.connect(lambda _c=False: self.start())
        row.addWidget(self.certify_button)
        row.addStretch(1)
        left.addLayout(row)
        prow = QtWidgets.QHBoxLayout()
        prow.setContentsMargins(0, 0, 0, 0)
        self.progress = QtWidgets.QProgressBar()
        self.progress.setObjectName("certificateProgress")
        self.progress.setRange(0, 0)  # busy: the closure's size is not known in advance
        self.progress.setTextVisible(True)
        self.progress.setMaximumHeight(16)
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setObjectName("certificateCancel")
        self.cancel_button.setToolTip("Stop the certificate's computation (nothing shown changes)")
        self.cancel_button.clicked.connect(self.cancel)
        prow.addWidget(self.progress, 1)
        prow.addWidget(self.cancel_button)
        self.progress_row = QtWidgets.QWidget()
        self.progress_row.setLayout(prow)
        self.progress_row.setVisible(False)
        left.addWidget(self.progress_row)
        left.addStretch(1)
        lw = QtWidgets.QWidget()
        lw.setLayout(left)
        lw.setMinimumWidth(250)
        h.addWidget(lw, 3)
        self.growth_plot, self.growth_pi, _ = plain_plot("cut depth", "new classes", cache=False)
        self.growth_plot.setObjectName("certificateGrowth")
        self.growth_plot.setMinimumSize(140, 110)
        self.growth_plot.setMaximumWidth(260)  # the numbers take the width
        self.growth_plot.setToolTip(TIPS["growth"])
        self.growth_pi.setLogMode(False, True)
        self.growth_curve = pg.PlotDataItem([], [], pen=pg.mkPen("#0072B2", width=2), symbol="o", symbolSize=6,
                                           symbolBrush="#0072B2", symbolPen=None)
        self.growth_pi.addItem(self.growth_curve)
        h.addWidget(self.growth_plot, 2)

    # ---------------------------------------------------------------- the workspace's state
    def set_state(self, state, uniform_limit_deg: float | None = None) -> None:
        """The workspace shows ``state``: a certificate of another mesh (session) is dropped (and
        its job cancelled); one of this mesh is kept through local steps and their undo."""
        if state is None or state.session != self.session:
            self._stop()
            self.certificate = None
            self.status = "none"
            self.session = None if state is None else state.session
            if state is not None:  # the uniform limit of the mesh as opened (its report is step 0's)
                self.uniform_limit_deg = None
        self.state = state
        if state is not None and state.step == 0:
            self.uniform_limit_deg = float(state.report.smallest_angle_deg["limit"])
        self._show()

    @property
    def busy(self) -> bool:
        return self._job is not None

    def ensure(self) -> None:
        """Start the certificate unless there is one of this mesh (or it is being computed)."""
        if self.state is not None and self.certificate is None and self._job is None:
            self.start()

    def start(self) -> bool:
        """Certify the mesh as opened (``state.base``) in the worker."""
        if self.state is None:
            self.message.emit("Open a mesh first: there is nothing to certify.")
            return False
        self._stop()
        mesh, cap = self.state.base, int(self.cap_box.value())
        # after steps (a session replayed): the opened mesh's uniform limit, from its own report
        want_uniform = self.uniform_limit_deg is None

        def work(progress, cancel):
            from . import certificate_panel as me  # looked up now: tests replace certify_mesh

            with _no_cyclic_gc():
                cert = me.certify_mesh(mesh, cap=cap, progress=lambda found, _cap: progress(float(found)),
                                       cancel=cancel)
            uniform = float(analyze_mesh(mesh, 0).smallest_angle_deg["limit"]) if want_uniform else None
            return cert, uniform

        job = BackgroundJob(work)
        self._job = job
        alive = while_alive(self)
        job.attach(self, progressed=alive(self._progressed), succeeded=alive(lambda r, j=job: self._done(j, r)),
                   cancelled=alive(lambda j=job: self._ended(j, "cancelled")),
                   failed=alive(lambda t, j=job: self._ended(j, "failed", t)))
        self.status = "running"
        self.progress.setFormat(f"Certifying {os.path.basename(mesh.path or 'the mesh')}…")
        self.progress_row.setVisible(True)
        self._show()
        job.start()
        return True

    def cancel(self) -> None:
        """Stop the computation: what was shown stays."""
        if self._job is not None:
            self._stop()
            self.status = "cancelled" if self.certificate is None else "done"
            self._show()

    def _stop(self) -> None:
        if self._job is not None:
            self._job.detach()
            self._job = None
        self.progress_row.setVisible(False)

    def shutdown(self) -> None:
        self._stop()

    def _progressed(self, found: float) -> None:
        self.progress.setFormat(f"Certifying: {grouped(int(found))} classes found…")

    def _done(self, job, result) -> None:
        if job is not self._job:
            return
        self._job = None
        self.progress_row.setVisible(False)
        cert, uniform = result
        self.certificate = cert
        if uniform is not None:
            self.uniform_limit_deg = uniform
        self.status = "done"
        self._show()
        self.ready.emit()

    def _ended(self, job, status: str, text: str = "") -> None:
        if job is not self._job:
            return
        self._job = None
        self.progress_row.setVisible(False)
        self.status = status if self.certificate is None else "done"
        if text:
            self.message.emit(f"The certificate: {text}")
            self._error = text
        self._show()

    # ---------------------------------------------------------------- values
    def element_values(self, key: str):
        """Per element of the mesh shown, the certificate's value for colour mode ``key`` (``None``
        until there is a certificate of this mesh)."""
        if self.certificate is None or self.state is None:
            return None
        return certificate_values(self.certificate, key, self.state.initial)

    # ---------------------------------------------------------------- text
    def _set(self, key: str, text: str) -> None:
        self.labels[key].setText(text)

    def _show(self) -> None:
        c = self.certificate
        if c is None:
            idle = {"none": "— (shown when the tab is opened, or press Certify)",
                    "running": "being computed…", "cancelled": "cancelled: press Certify to compute it",
                    "failed": "failed: " + getattr(self, "_error", "")}[self.status]
            for k in self.labels:
                self._set(k, "—")
            self._set("classes", idle if self.state is not None else "— (no mesh open)")
            if self.uniform_limit_deg is not None:
                self._set("uniform", f"{self.uniform_limit_deg:.4f}°")
            self.growth_curve.setData([], [])
            self.growth_pi.setTitle(None)
            self.applies.setText("")
            return
        n_el, n_sh = c.n_elements, len(c.shapes)
        if c.closed:
            self._set("classes", f"<b>{grouped(c.classes)}</b> classes, closed "
                                 f"(from {grouped(n_sh)} shapes of {grouped(n_el)} elements)")
            self._set("certified", f"<b>{c.certified_smallest_angle_deg:.4f}°</b>: a bound for every local "
                                   f"refinement")
        else:
            self._set("classes", f"<b>not closed within {grouped(c.cap)}</b> ({grouped(c.classes)} found so far)")
            self._set("certified", f"{c.certified_smallest_angle_deg:.4f}° (smallest found so far: not a bound)")
        self._set("initial", f"{c.initial_smallest_angle_deg:.4f}°")
        self._set("rs", f"{c.rosenberg_stenger_deg:.4f}°")
        self._set("uniform", "—" if self.uniform_limit_deg is None else f"{self.uniform_limit_deg:.4f}°")
        g = list(c.growth)
        shown = ", ".join(grouped(int(x)) for x in g[:12]) + (f", … ({len(g)} depths)" if len(g) > 12 else "")
        self._set("growth", shown + ("" if c.closed else " (stopped by the cap)"))
        x = np.arange(len(g), dtype=np.float64)
        y = np.asarray(g, dtype=np.float64)
        self.growth_curve.setData(x[y > 0], y[y > 0])
        every = max(1, -(-len(g) // 8))  # whole depths, at most about 8 labels
        self.growth_pi.getAxis("bottom").setTicks([[(float(k), str(k)) for k in range(0, len(g), every)]])
        self.growth_pi.setXRange(0, max(len(g) - 1, 1), padding=0.08)
        self.growth_pi.setTitle("new classes per cut depth", size="8pt", color="k")
        step = self.state.step if self.state is not None else 0
        if step:
            self.applies.setText(f"Certificate of the mesh as opened; it <b>still holds</b> after {step} local "
                                 f"step{'s' if step != 1 else ''}: the refined mesh's shapes are in it (kept, not "
                                 f"recomputed); its colour modes give each element the values of the opened "
                                 f"element it lies in (bounds for it too).")
        else:
            self.applies.setText("Certificate of the mesh as opened: it holds for every local refinement of it.")

    def summary(self) -> dict:
        """The numbers the panel shows (for tests and the status bar)."""
        c = self.certificate
        return {} if c is None else {"classes": c.classes, "closed": c.closed,
                                     "certified_smallest_angle_deg": c.certified_smallest_angle_deg,
                                     "uniform_limit_deg": self.uniform_limit_deg}

"""The audit of the paper's claims in the window: a table per claim and its counterexamples.

:func:`fourtle.core.audit.run_audit` runs in a worker thread; clicking a counterexample makes it
the current triangle (one undo step), and selecting a claim announces it with
:attr:`AuditPanel.claimSelected` (the atlas paints where it fails; the two are connected in
:func:`fourtle.gui.atlas_actions.install_atlas`, never directly).
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from ...core.audit import MAX_SAMPLES, AuditReport, Counterexample, run_audit
from ...core.triangle import Triangle
from .. import style
from ..worker import BackgroundJob, wait_for
from ..document import Document

DEFAULT_SAMPLES = 10_000
DEFAULT_SEED = 1
#: The largest audit the spin box offers: ~0.5 s per 100 000 samples, and memory for the arrays.
MAX_PANEL_SAMPLES = min(MAX_SAMPLES, 2_000_000)

CLAIM_COLUMNS = ("Claim", "Reference", "Tested", "Hypothesis met", "Violations", "Regardless of hyp.",
                 "Exact re-check")
CE_COLUMNS = ("Claim", "Kind", "γ, β, α", "K", "Paper's value", "Exact", "Hyp. met", "Confirmed")


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


class AuditPanel(QtWidgets.QWidget):
    """Run the audit and browse what it found.

    Parameters
    ----------
    document : where a clicked counterexample is loaded.
    """

    #: The claim key selected in the table ("" when none).
    claimSelected = QtCore.Signal(str)
    #: A finished :class:`~fourtle.core.audit.AuditReport`.
    reportReady = QtCore.Signal(object)
    #: True while an audit runs.
    runningChanged = QtCore.Signal(bool)

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.report: AuditReport | None = None
        self.last_error: str | None = None
        self._job: BackgroundJob | None = None
        self._keys: list[str] = []
        self._counterexamples: list[tuple[str, Counterexample]] = []

        self.samples = QtWidgets.QSpinBox()
        self.samples.setObjectName("auditSamples")
        self.samples.setRange(100, MAX_PANEL_SAMPLES)
        self.samples.setSingleStep(10_000)
        self.samples.setGroupSeparatorShown(True)
        self.samples.setValue(DEFAULT_SAMPLES)
        self.samples.setToolTip("Random triangles: uniform over the region, near-degenerate, near-right, "
                                "and exactly on the boundary curves")
        self.seed = QtWidgets.QSpinBox()
        self.seed.setObjectName("auditSeed")
        self.seed.setRange(0, 2**31 - 1)
        self.seed.setValue(DEFAULT_SEED)
        self.seed.setToolTip("The same samples and seed always give the same report")
        self.run_button = QtWidgets.QPushButton("Run audit")
        self.run_button.setObjectName("auditRun")
        self.run_button.clicked.connect(lambda: self.run())
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setObjectName("auditCancel")
        self.cancel_button.setVisible(False)
        self.cancel_button.clicked.connect(self.cancel)
        self.progress = QtWidgets.QProgressBar()
        self.progress.setObjectName("auditProgress")
        self.progress.setRange(0, 1000)
        self.progress.setMaximumWidth(160)
        self.progress.setVisible(False)
        top = QtWidgets.QHBoxLayout()
        top.addWidget(QtWidgets.QLabel("Samples"))
        top.addWidget(self.samples)
        top.addWidget(QtWidgets.QLabel("Seed"))
        top.addWidget(self.seed)
        top.addWidget(self.run_button)
        top.addWidget(self.cancel_button)
        top.addWidget(self.progress)
        top.addStretch(1)

        self.summary = QtWidgets.QLabel("Run the audit to test every published claim on random triangles.")
        self.summary.setObjectName("auditSummary")
        self.summary.setWordWrap(True)
        self.claims = self._table("auditClaims", CLAIM_COLUMNS)
        self.claims.itemSelectionChanged.connect(self._on_claim_selection)
        self.counterexamples = self._table("auditCounterexamples", CE_COLUMNS)
        self.counterexamples.setToolTip("Click a counterexample to make it the current triangle")
        self.counterexamples.cellClicked.connect(lambda row, _col: self.load_counterexample(row))
        self.counterexamples.cellActivated.connect(lambda row, _col: self.load_counterexample(row))
        ce_label = QtWidgets.QLabel("Worst counterexample of each claim (click one to load it):")

        split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
        split.setChildrenCollapsible(False)
        split.addWidget(self.claims)
        box = QtWidgets.QWidget()
        bl = QtWidgets.QVBoxLayout(box)
        bl.setContentsMargins(0, 0, 0, 0)
        bl.addWidget(ce_label)
        bl.addWidget(self.counterexamples, 1)
        split.addWidget(box)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(top)
        lay.addWidget(self.summary)
        lay.addWidget(split, 1)

    @staticmethod
    def _table(name: str, columns) -> QtWidgets.QTableWidget:
        t = QtWidgets.QTableWidget(0, len(columns))
        t.setObjectName(name)
        t.setHorizontalHeaderLabels(list(columns))
        t.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        t.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        t.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        t.verticalHeader().setVisible(False)
        t.verticalHeader().setDefaultSectionSize(t.fontMetrics().height() + 8)  # compact rows
        t.horizontalHeader().setStretchLastSection(True)
        t.setAlternatingRowColors(False)
        return t

    # ------------------------------------------------------------------ running
    @property
    def running(self) -> bool:
        return self._job is not None

    def run(self, samples: int | None = None, seed: int | None = None) -> None:
        """Start the audit in a worker (with the spin boxes' values unless given)."""
        if samples is not None:
            self.samples.setValue(int(samples))
        if seed is not None:
            self.seed.setValue(int(seed))
        n, s = self.samples.value(), self.seed.value()
        self._drop_job()
        self.last_error = None
        job = BackgroundJob(lambda progress, cancel: run_audit(n, s, progress=progress, cancel=cancel))
        job.attach(self, progressed=self._on_progress, succeeded=self._on_report,
                   cancelled=self._on_cancelled, failed=self._on_failed)
        self._job = job
        self._busy(True)
        self.progress.setRange(0, 0)  # busy until the first fraction arrives
        self.summary.setText(f"Auditing {n:,} triangles (seed {s})…")
        self.runningChanged.emit(True)
        job.start()

    def cancel(self) -> None:
        if self._job is None:
            return
        self._drop_job()
        self._busy(False)
        self.summary.setText("Audit cancelled." + (" The table shows the previous report." if self.report else ""))
        self.runningChanged.emit(False)

    def shutdown(self) -> None:
        job = self._job
        self._drop_job()
        if job is not None:
            job.wait(5000)

    def wait_until_done(self, timeout_ms: int = 30_000) -> bool:
        """Run the event loop until the running audit is over (tests, shots)."""
        return wait_for(lambda: self._job is None, timeout_ms)

    def _drop_job(self) -> None:
        job, self._job = self._job, None
        if job is not None:
            job.detach()

    def _busy(self, busy: bool) -> None:
        self.run_button.setEnabled(not busy)
        self.cancel_button.setVisible(busy)
        self.progress.setVisible(busy)
        self.progress.setRange(0, 1000)
        self.progress.setValue(0)

    def _current(self) -> bool:
        return self._job is not None and self.sender() is self._job

    def _on_progress(self, f: float) -> None:
        if self._current():
            self.progress.setRange(0, 1000)
            self.progress.setValue(int(round(1000 * f)))

    def _on_report(self, report: AuditReport) -> None:
        if not self._current():
            return
        self._job = None
        self._busy(False)
        self.show_report(report)
        self.runningChanged.emit(False)

    def _on_cancelled(self) -> None:
        if not self._current():
            return
        self._job = None
        self._busy(False)
        self.summary.setText("Audit cancelled.")
        self.runningChanged.emit(False)

    def _on_failed(self, text: str) -> None:
        if not self._current():
            return
        self._job = None
        self.last_error = text
        self._busy(False)
        self.summary.setText(f"The audit failed: {text}")
        self.runningChanged.emit(False)

    # ------------------------------------------------------------------ showing
    def show_report(self, report: AuditReport) -> None:
        """Fill both tables from ``report``."""
        self.report = report
        failing = [r for r in report.claims.values() if r.violations]
        self.summary.setText(
            f"{report.samples:,} triangles, seed {report.seed}, in {report.seconds:.2f} s"
            f" ({report.capped:,} with more than {report.max_classes:,} classes not tested)."
            f" {len(failing)} of {len(report.claims)} claims fail with their hypothesis met;"
            f" every listed counterexample was re-checked with exact integers.")
        previous = self.selected_claim()
        self._keys = list(report.claims)
        t = self.claims
        t.blockSignals(True)
        t.setRowCount(len(self._keys))
        for row, key in enumerate(self._keys):
            r = report.claims[key]
            cells = (r.title, r.ref, f"{r.tested:,}", f"{r.hypothesis_met:,}", f"{r.violations:,}",
                     f"{r.violations_any:,}", f"{r.confirmed}/{r.checked} confirmed")
            colour = QtGui.QColor(style.FAILS if r.violations else style.HOLDS)
            for col, text in enumerate(cells):
                it = QtWidgets.QTableWidgetItem(text)
                it.setData(QtCore.Qt.ItemDataRole.UserRole, key)
                it.setBackground(colour)
                if col >= 2:
                    it.setTextAlignment(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
                it.setToolTip(f"{r.title} ({r.ref}); hypothesis: {r.hypothesis}")
                t.setItem(row, col, it)
        t.resizeColumnsToContents()
        t.blockSignals(False)
        self._counterexamples = []
        for key in self._keys:
            r = report.claims[key]
            if r.counterexample is not None:
                self._counterexamples.append((key, r.counterexample))
            if r.counterexample_any is not None and r.counterexample_any is not r.counterexample:
                self._counterexamples.append((key, r.counterexample_any))
        c = self.counterexamples
        c.setRowCount(len(self._counterexamples))
        for row, (key, ce) in enumerate(self._counterexamples):
            r = report.claims[key]
            cells = (r.title, ce.kind.replace("_", "-"), style.angles_text(ce.angles_deg), f"{ce.K:,}", _fmt(ce.value),
                     _fmt(ce.observed), _fmt(ce.hypothesis_met), _fmt(ce.confirmed))
            for col, text in enumerate(cells):
                it = QtWidgets.QTableWidgetItem(text)
                it.setToolTip("Vertices " + ", ".join(f"({x:.9g}, {y:.9g})" for x, y in ce.vertices)
                              + f"; squared edges {ce.squared_edges}")
                c.setItem(row, col, it)
        c.resizeColumnsToContents()
        if previous in self._keys:
            self.select_claim(previous)
        self.reportReady.emit(report)

    def selected_claim(self) -> str | None:
        rows = self.claims.selectionModel().selectedRows() if self.claims.selectionModel() else []
        if not rows:
            return None
        return self._keys[rows[0].row()] if rows[0].row() < len(self._keys) else None

    def select_claim(self, key: str | None) -> None:
        """Select the claim ``key`` in the table (None clears); emits :attr:`claimSelected`."""
        if key is None or key not in self._keys:
            self.claims.clearSelection()
            return
        self.claims.selectRow(self._keys.index(key))

    def _on_claim_selection(self) -> None:
        self.claimSelected.emit(self.selected_claim() or "")

    def counterexample(self, row: int) -> tuple[str, Counterexample]:
        return self._counterexamples[row]

    @property
    def counterexample_count(self) -> int:
        return len(self._counterexamples)

    def load_counterexample(self, row: int) -> None:
        """Make counterexample ``row`` the current triangle (one undo step), exactly."""
        if not 0 <= row < len(self._counterexamples):
            return
        key, ce = self._counterexamples[row]
        title = self.report.claims[key].title if self.report else key
        t = Triangle.from_squared_edges(*ce.squared_edges)
        self.doc.set_triangle(t, f"Counterexample of {title}")
        self.select_claim(key)

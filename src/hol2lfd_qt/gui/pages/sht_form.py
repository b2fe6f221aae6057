"""The SHT page's form: the object, sphere, rotation and views controls (in a scroll area,
so the page works at 800 × 600) and the pictures. A mixin of
:class:`hol2lfd_qt.gui.pages.sht.ShtPage`, which adds the behaviour."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QAbstractSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from hol2lfd_qt.app.sht import BACKENDS
from hol2lfd_qt.gui.sht_jobs import KERNEL_CHOICES, SOURCES
from hol2lfd_qt.gui.widgets import (
    ImageView,
    PathField,
    ScrollContentLayout,
    combo,
    double_spin,
    error_label,
    int_spin,
)


def _hrow(*widgets) -> QHBoxLayout:
    row = QHBoxLayout()
    for w in widgets:
        row.addWidget(w, 1 if isinstance(w, QAbstractSpinBox) else 0)
    row.addStretch(0)
    return row


class ShtForm:
    """Builds the SHT page's widgets (``self.settings``, ``note_banner`` and
    ``status_banner`` come from :class:`~hol2lfd_qt.gui.pages.base.Page`)."""

    # -- building -------------------------------------------------------------------------
    def _controls_column(self, outer: QHBoxLayout) -> QVBoxLayout:
        """The controls in a scroll area (usable at 800 × 600), beside the pictures."""
        left_w = QWidget()
        left = ScrollContentLayout(left_w)  # no resize recursion (issue 26, 1)
        left.setContentsMargins(0, 0, 4, 0)
        scroll = QScrollArea()
        scroll.setObjectName("sht_scroll")
        scroll.setWidgetResizable(True)
        scroll.setWidget(left_w)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
        scroll.setMinimumWidth(360)
        self.scroll = scroll
        outer.addWidget(scroll, 1)  # a quarter of a wide window, never below its need
        return left

    def _fit_controls(self) -> None:
        """The controls' column as wide as its content needs beside a vertical scroll bar:
        the forms never scroll sideways unless the window is narrower than that."""
        for form in self.scroll.widget().findChildren(QFormLayout):
            form.setRowWrapPolicy(QFormLayout.RowWrapPolicy.WrapLongRows)
        need = self.scroll.widget().minimumSizeHint().width()
        bar = self.scroll.verticalScrollBar().sizeHint().width()
        frame = 2 * self.scroll.frameWidth()
        self.scroll.setMinimumWidth(max(300, need + bar + frame))

    @staticmethod
    def _dspin(name, lo, hi, val, dec=3, step=1.0, suffix=""):
        return double_spin(name, lo, hi, val, decimals=dec, step=step, suffix=suffix)

    def _object_box(self) -> QGroupBox:
        obox = QGroupBox("Object")
        of = QFormLayout(obox)
        self.source = combo("sht_source", SOURCES)
        self.csv_field = PathField(
            "Point cloud",
            "CSV (*.csv *.txt);;All files (*)",
            settings=self.settings,
            settings_key="sht_csv",
        )
        self.csv_field.setObjectName("sht_csv")
        self.size = self._dspin("sht_size", 0.05, 200.0, 3.0, dec=3, step=0.1, suffix=" µm")
        self.size.setToolTip("radius of the example object")
        self.object_info = QLabel("")
        self.object_info.setObjectName("sht_object_info")
        self.object_info.setWordWrap(True)
        of.addRow("Source:", self.source)
        of.addRow("CSV:", self.csv_field)
        of.addRow("Example size a:", self.size)
        of.addRow(self.object_info)
        return obox

    def _sphere_box(self) -> QGroupBox:
        sbox = QGroupBox("Sphere")
        sf = QFormLayout(sbox)
        self.wavelength = self._dspin(
            "sht_wavelength", 1.0, 1e6, 500.0, dec=1, step=10.0, suffix=" nm"
        )
        self.radius = self._dspin("sht_radius", 0.001, 1e6, 9.0, dec=3, step=0.5, suffix=" µm")
        self.radius.setToolTip("radius R of the observation sphere (> object radius a)")
        self.lmax = int_spin("sht_lmax", 0, 8192, 0)
        self.lmax.setSpecialValueText("auto (band limit)")
        self.lmax.setKeyboardTracking(False)
        self.kernel = combo("sht_kernel", KERNEL_CHOICES)

        self.backend = combo("sht_backend", [(k, k) for k in BACKENDS])
        sf.addRow("Wavelength λ:", self.wavelength)
        sf.addRow("Radius R:", self.radius)
        sf.addRow("lmax:", self.lmax)
        sf.addRow("Kernel:", self.kernel)
        sf.addRow("Backend:", self.backend)
        return sbox

    def _plan_rows(self, left: QVBoxLayout) -> None:
        self.plan_label = QLabel("")
        self.plan_label.setObjectName("sht_plan")
        self.plan_label.setWordWrap(True)
        self.plan_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        left.addWidget(self.plan_label)
        self.warning = self.note_banner()  # the accuracy warning
        left.addWidget(self.warning)
        self.plan_status = error_label()
        self.plan_status.setObjectName("sht_plan_status")
        left.addWidget(self.plan_status)

    def _field_buttons(self) -> QHBoxLayout:
        row = QHBoxLayout()
        self.run_button = QPushButton("Run field")
        self.run_button.setObjectName("sht_run")
        self.run_button.setToolTip("Compute the field on the sphere")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setObjectName("sht_cancel")
        self.save_button = QPushButton("Save field…")
        self.save_button.setObjectName("sht_save")
        self.save_button.setToolTip("Write the field (npz) and its amplitude/phase maps (PNG)")
        for b in (self.run_button, self.cancel_button, self.save_button):
            row.addWidget(b)
        return row

    def _rotate_box(self) -> QGroupBox:
        rbox = QGroupBox("Rotate the hologram (z-y-z, active)")
        box = QVBoxLayout(rbox)
        rl = QHBoxLayout()
        box.addLayout(rl)
        self.alpha = self._dspin("sht_alpha", -360, 360, 0.0, dec=1, step=5.0, suffix=" °")
        self.beta = self._dspin("sht_beta", -180, 180, 0.0, dec=1, step=5.0, suffix=" °")
        self.gamma = self._dspin("sht_gamma", -360, 360, 0.0, dec=1, step=5.0, suffix=" °")
        for lab, w in (("α", self.alpha), ("β", self.beta), ("γ", self.gamma)):
            rl.addWidget(QLabel(lab))
            rl.addWidget(w, 1)
        self.rotate_button = QPushButton("Rotate")
        self.rotate_button.setObjectName("sht_rotate")
        box.addLayout(_hrow(self.rotate_button))  # its own row: the column stays narrow
        return rbox

    def _views_box(self) -> QGroupBox:
        vbox = QGroupBox("Views → quilt")
        vf = QFormLayout(vbox)
        self.theta_min = self._dspin("sht_theta_min", -89, 89, -20.0, dec=1, suffix=" °")
        self.theta_max = self._dspin("sht_theta_max", -89, 89, 20.0, dec=1, suffix=" °")
        self.cols = int_spin("sht_cols", 1, 64, 8)
        self.rows = int_spin("sht_rows", 1, 64, 6)
        self.n_label = QLabel("")
        self.aperture = self._dspin("sht_aperture", 0.5, 89, 25.0, dec=1, suffix=" °")
        self.focus = self._dspin("sht_focus", -1e6, 1e6, 0.0, dec=3, step=0.1, suffix=" µm")
        self.fov = self._dspin("sht_fov", 0.0, 1e6, 0.0, dec=3, step=0.5, suffix=" µm")
        self.fov.setSpecialValueText("auto (2.2 a)")
        self.pixels = int_spin("sht_pixels", 0, 4096, 0, suffix=" px")
        self.pixels.setSpecialValueText("auto")
        vf.addRow("θ horizontal:", _hrow(self.theta_min, QLabel("to"), self.theta_max))
        vf.addRow("Views N_h × N_v:", _hrow(self.cols, QLabel("×"), self.rows, self.n_label))
        vf.addRow("Aperture ψ:", self.aperture)
        vf.addRow("Focus:", self.focus)
        vf.addRow("Field of view:", self.fov)
        vf.addRow("Pixels:", self.pixels)
        self.views_button = QPushButton("Make views and quilt")
        self.views_button.setObjectName("sht_views")
        vf.addRow(self.views_button)
        return vbox

    def _progress_rows(self, left: QVBoxLayout) -> None:
        self.progress_bar = QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setValue(0)
        self.progress_bar.setFormat("%p %")
        left.addWidget(self.progress_bar)
        self.status = self.status_banner()
        left.addWidget(self.status)

    def _pictures(self) -> QSplitter:
        right = QSplitter(Qt.Orientation.Vertical)
        maps = QWidget()
        ml = QVBoxLayout(maps)
        ml.setContentsMargins(0, 0, 0, 0)
        self.field_info = QLabel("no field yet: Run field")
        self.field_info.setObjectName("sht_field_info")
        self.field_info.setWordWrap(True)
        ml.addWidget(self.field_info)
        mrow = QHBoxLayout()
        self.amp_view = ImageView(placeholder="amplitude |f| on the sphere")
        self.amp_view.setObjectName("sht_amplitude")
        self.phase_view = ImageView(placeholder="phase arg f on the sphere")
        self.phase_view.setObjectName("sht_phase")
        for title, view in (
            ("Amplitude |f| / max", self.amp_view),
            ("Phase arg f (−π black … π white)", self.phase_view),
        ):
            col = QVBoxLayout()
            col.addWidget(QLabel(title))
            col.addWidget(view, 1)
            mrow.addLayout(col, 1)
        ml.addLayout(mrow, 1)
        axes = QLabel(
            "equirectangular: longitude φ 0 → 2π left to right, colatitude θ 0 "
            "(north pole, +z) → π top to bottom"
        )
        axes.setWordWrap(True)
        ml.addWidget(axes)
        right.addWidget(maps)
        live = QWidget()
        ll = QVBoxLayout(live)
        ll.setContentsMargins(0, 0, 0, 0)
        self.view_label = QLabel("decoded view (live while the views are made)")
        self.view_label.setObjectName("sht_view_label")
        self.view_label.setWordWrap(True)
        ll.addWidget(self.view_label)
        self.live_view = ImageView(placeholder="no view yet: Make views")
        self.live_view.setObjectName("sht_live_view")
        ll.addWidget(self.live_view, 1)
        right.addWidget(live)
        right.setSizes([380, 380])
        return right

"""Input page: preset, data folder, the hologram (an EXR pair or one .mat/.npy/BMP file, by
the dialog or dropped), its variable and family, config, recent files; the dataset card."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
)

from hol2lfd_qt.app.presets import list_presets
from hol2lfd_qt.app.sources import open_dropped, open_source
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.jobs import load_inputs, open_preset
from hol2lfd_qt.gui.models import dataset_card, hologram_thumbnail
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.input_source import (
    HOLOGRAM_FILTER,
    chooser,
    config_beside,
    fill_families,
    fill_recent,
    fill_variables,
    partner,
    single_file,
    source_rows,
    split_pair,
)
from hol2lfd_qt.gui.widgets import ComboBox, ImageView, PathField, card_label
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.io.exr import check_pair
from hol2lfd_qt.progress import CancelToken

EXR_FILTER = "OpenEXR files (*.exr);;All files (*)"
CONFIG_FILTER = "NRSH config (*.txt);;All files (*)"
NO_PRESET = "(no preset)"
CARD_ROWS = (
    "Preset",
    "Name",
    "Family",
    "Format",
    "Variable",
    "Size",
    "Pitch",
    "Physical size",
    "Wavelengths",
    "Memory",
    "Config",
    "Files",
)


class InputPage(Page):
    key = "input"
    title = "Input"
    loaded = Signal(object)  # the Hologram, once loaded

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        self._pair_error = False  # the named pair failed its header check
        lay = self.scroll_layout()
        row = QHBoxLayout()
        lay.addLayout(row, 1)
        left = QVBoxLayout()
        row.addLayout(left, 3)
        left.addWidget(self._files_box())
        left.addWidget(self._card_box())
        left.addStretch(1)
        row.addLayout(self._thumb_column(), 2)
        self._loading: Job | None = None
        self._loading_files: tuple = ()  # (real, imag, config) of the load running
        self._load_again = False  # Enter named other files while a load ran
        self._connect()
        self.refresh_presets()
        self.refresh_recent()
        self._restore_data_dir()

    # -- building -------------------------------------------------------------------------
    def _files_box(self) -> QGroupBox:
        box = QGroupBox("Hologram files")
        form = QFormLayout(box)
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        self.preset_combo = ComboBox()
        self.preset_combo.setObjectName("preset")
        self.preset_combo.setToolTip("A preset fills every field: files, config and sweep")
        form.addRow("Preset:", self.preset_combo)
        self.data_dir_field = PathField(
            "Data folder", "", settings=self.settings, settings_key="data", directory=True
        )
        self.data_dir_field.setObjectName("data_dir")
        self.data_dir_field.edit.setPlaceholderText(
            "folder of the datasets' EXR files (default: $HOL2LFD_DATA_DIR, else beside the preset)"
        )
        form.addRow("Data folder:", self.data_dir_field)
        self.real_field = PathField(
            "Hologram file", HOLOGRAM_FILTER, settings=self.settings, settings_key="exr"
        )
        self.real_field.edit.setPlaceholderText(
            "an EXR real part, or one .mat / .npy / .npz / BMP hologram file (or drop it here)"
        )
        self.imag_field = PathField(
            "Imaginary part (EXR)", EXR_FILTER, settings=self.settings, settings_key="exr"
        )
        self.imag_field.edit.setPlaceholderText("only for an EXR pair")
        self.config_field = PathField(
            "NRSH config", CONFIG_FILTER, settings=self.settings, settings_key="config"
        )
        self.config_field.edit.setPlaceholderText(
            "optional: NRSH .txt (else the preset's, else BCOM defaults)"
        )
        form.addRow("Hologram / real part:", self.real_field)
        form.addRow("Imaginary part:", self.imag_field)
        self.variable_combo = chooser("variable", "The array of the file that holds the hologram")
        self.variable_combo.setEnabled(False)
        self.family_combo = chooser("family", "The NRSH dataset family (its loader rules)")
        fill_families(self.family_combo)
        choose = QHBoxLayout()
        choose.addWidget(self.variable_combo, 1)
        choose.addWidget(QLabel("Family:"))
        choose.addWidget(self.family_combo, 1)
        form.addRow("Variable:", choose)
        form.addRow("Config:", self.config_field)
        self.recent_combo = ComboBox()
        self.recent_combo.setObjectName("recent")
        self.recent_combo.setSizeAdjustPolicy(
            ComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
        )
        self.recent_combo.setMinimumContentsLength(20)
        form.addRow("Recent:", self.recent_combo)
        self.load_button = QPushButton("Load hologram")
        self.load_button.setObjectName("load")
        self.load_button.setDefault(True)
        buttons = QHBoxLayout()
        buttons.addWidget(self.load_button)
        buttons.addStretch(1)
        form.addRow(buttons)
        return box

    def _card_box(self) -> QGroupBox:
        card_box = QGroupBox("Dataset")
        self.card_form = QFormLayout(card_box)
        self.card_form.setLabelAlignment(Qt.AlignmentFlag.AlignRight)
        self.card_labels: dict[str, QLabel] = {}
        for key in CARD_ROWS:
            lab = card_label("—")
            lab.setObjectName("card_" + key.lower().replace(" ", "_"))
            self.card_labels[key] = lab
            self.card_form.addRow(key + ":", lab)
        return card_box

    def _thumb_column(self) -> QVBoxLayout:
        right = QVBoxLayout()
        right.addWidget(QLabel("Amplitude of the hologram (first channel)"))
        self.thumb = ImageView(placeholder="no hologram loaded")
        self.thumb.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        right.addWidget(self.thumb, 1)
        return right

    def _connect(self) -> None:
        self.load_button.clicked.connect(self.load)
        self.preset_combo.activated.connect(self._preset_chosen)
        self.recent_combo.activated.connect(self._recent_chosen)
        for f in (self.real_field, self.imag_field):
            f.drop_sets_text = False  # _dropped fills both fields at once
            f.dropped.connect(self._dropped)
        self.real_field.changed.connect(self._files_changed)
        self.imag_field.changed.connect(self._files_changed)
        self.variable_combo.activated.connect(self._files_changed)
        self.family_combo.activated.connect(self._files_changed)
        for f in (self.real_field, self.imag_field, self.config_field):
            f.submitted.connect(self.submit)  # Enter loads (the user guide says so)
            f.fallback_dir = lambda: self.model.data_dir  # Browse… opens there at first
        self.data_dir_field.changed.connect(lambda t: self.model.set_data_dir(t or None))
        self.model.on("data_dir", self._data_dir_changed)

    # -- data folder ----------------------------------------------------------------------
    def _restore_data_dir(self) -> None:
        saved = self.settings.get("data/dir", "")
        if saved and self.model.data_dir is None:
            self.model.set_data_dir(saved)
        elif self.model.data_dir is not None:
            self._data_dir_changed(self.model.data_dir)

    def _data_dir_changed(self, folder) -> None:
        text = str(folder) if folder else ""
        if self.data_dir_field.text() != text:
            self.data_dir_field.edit.setText(text)

    # -- presets and recent files -------------------------------------------------------
    def refresh_presets(self) -> None:
        self.preset_combo.clear()
        self.preset_combo.addItem(NO_PRESET, None)
        try:
            paths = list_presets()
        except OSError as err:
            self.log(f"presets folder not readable: {err}", "warning")
            return
        for p in paths:
            self.preset_combo.addItem(p.stem, str(p))

    def refresh_recent(self) -> None:
        fill_recent(self.recent_combo, self.settings.recent_pairs())

    def _recent_chosen(self, index: int) -> None:
        d = self.recent_combo.itemData(index)
        if not d:
            return
        self.set_files(
            d["real"], d["imag"], d.get("config", ""),
            variable=d.get("variable", ""), family=d.get("family", ""),
        )  # fmt: skip
        self.load()

    def _dropped(self, paths: list[str]) -> None:
        """Files dropped on a field: an EXR pair (in either order, or one half: its partner
        by name), or one hologram file / folder / set (app.sources.open_dropped)."""
        if all(p.lower().endswith(".exr") for p in paths) and len(paths) <= 2:
            real, imag = split_pair(paths) if len(paths) == 2 else (paths[0], None)
            if len(paths) == 1 and partner(paths[0]) is not None:
                real, imag = split_pair([paths[0], partner(paths[0])])
            if real and imag:
                self.set_files(real, imag)
            elif len(paths) == 1:
                self.real_field.set_text(paths[0])  # the imaginary part is still to come
            return

        try:
            src = open_dropped(paths)
        except Hol2LFDError as err:
            self.report_error("input files", err)
            return
        self.set_files(str(src.paths[0]), "")

    def _preset_chosen(self, index: int) -> None:
        path = self.preset_combo.itemData(index)
        if path:
            self.load_preset(path)
        else:
            self.model.set_preset(None)
            self.card_labels["Preset"].setText("—")

    def _show_current_preset(self) -> None:
        """The drop-down names the preset in use (after a refused choice, too)."""
        name = self.model.preset.name if self.model.preset is not None else NO_PRESET
        i = self.preset_combo.findText(name)
        self.preset_combo.setCurrentIndex(max(i, 0))

    def select_preset(self, name: str) -> None:
        """Choose the preset called ``name`` in the drop-down (as a user would)."""
        i = self.preset_combo.findText(name)
        if i < 0:
            self.report_error("preset", LookupError(f"no preset named {name!r}"))
            return
        self.preset_combo.setCurrentIndex(i)
        self._preset_chosen(i)

    def load_preset(self, source) -> None:
        """Load a preset (path, name or Preset) and find its files in the data folder; a
        preset whose files are missing is refused and changes nothing."""
        label = Path(source).stem if isinstance(source, str | Path) else source.name
        demo = " (a synthetic demo is made on first use)" if "demo" in label.lower() else ""
        self.begin("preset", f"loading preset {label}…{demo}", steps=False)  # no "(0 %)"
        self.start_worker(
            make_job(open_preset, source, self.model.data_dir, cancel=CancelToken(), name="preset"),
            result=self._preset_loaded,
            error=self._preset_failed,
        )

    def load_preset_object(self, preset) -> None:
        """Load an already built Preset (e.g. the demo rescaled to another size)."""
        i = self.preset_combo.findText(preset.name)
        if i >= 0:
            self.preset_combo.setCurrentIndex(i)
        self.load_preset(preset)

    def _preset_failed(self, err) -> None:
        self._show_current_preset()
        self.report_error("preset", err)

    def _preset_loaded(self, out) -> None:
        preset, real, imag = out
        self.model.set_preset(preset)
        self.card_labels["Preset"].setText(
            f"{preset.name}: {preset.description}" if preset.description else preset.name
        )
        cfg = preset.config.path
        self.set_files(str(real), str(imag or ""), str(Path(cfg).resolve()) if cfg else "")
        self.finish("preset", f"{preset.name}: {preset.description or 'files found'}")
        self.load()

    # -- loading ------------------------------------------------------------------------
    def set_files(self, real: str, imag: str, config=None, *, variable="", family="") -> None:
        """Fill the file fields together: the pair is checked once, when both are in
        (filling one after the other compared the new real part with the old imaginary
        one: a spurious "differ in size"). ``variable`` and ``family`` choose a single
        file's array and loader rules ('' = the file's own; a variable the file no
        longer holds is said in the log)."""
        self._filling = True
        try:
            self.variable_combo.setCurrentIndex(0)
            self.family_combo.setCurrentIndex(max(self.family_combo.findData(family), 0))
            self.real_field.set_text(real)
            self.imag_field.set_text(imag)
            if config is not None:
                self.config_field.set_text(config)
        finally:
            self._filling = False
        self._files_changed()
        i = self.variable_combo.findData(variable) if variable else 0
        if i < 0:
            self.log(f"{Path(real).name} no longer holds {variable!r}: its own used", "warning")
        elif i > 0 and self.variable() != variable:
            self.variable_combo.setCurrentIndex(i)
            self._files_changed()  # the card of that array

    def _files_changed(self, _text: str = "") -> None:
        """Fill the card from the EXR headers as soon as both files are named; the card
        says the loaded hologram is not the one named until Load. A pair that checks out
        replaces an earlier error about the files."""
        real, imag = self.real_field.text(), self.imag_field.text()
        if getattr(self, "_filling", False):
            return
        if single_file(real, imag):
            self._source_changed(real)
            return
        if not (real and imag):
            return

        try:
            ri, _ = check_pair(real, imag)
        except (Hol2LFDError, OSError) as err:
            self._pair_error = True
            self.report_error("input files", err)
            self._clear_card()
            return
        self._pair_error = False
        if self.model.status.state == "error" and self.model.status.page == self.key:
            self.finish("input files", f"{Path(real).name} + {Path(imag).name}: "
                        f"{ri.width} × {ri.height}, not loaded yet", log=False)  # fmt: skip
        for key, text in (("Family", "—"), ("Format", "exr-pair"), ("Variable", "—")):
            self.card_labels[key].setText(text)
        self._fill_card(
            name=Path(real).stem,
            width=ri.width,
            height=ri.height,
            channels=len(ri.channels),
            source="header only (not loaded yet: Load hologram)",
        )
        if self._shows_other_files(real, imag):
            self.thumb.set_placeholder("not loaded yet: Load hologram")
            self.thumb.set_image(None)
            self.card_labels["Config"].setText("—")

    def _source_changed(self, path: str) -> None:
        """One hologram file named: its header's card (family, format, variable, size,
        the file's sampling) and the variable chooser of its arrays."""

        try:
            src = open_source(path, variable=self.variable() or None,
                              family=self.family() or None)  # fmt: skip
        except (Hol2LFDError, OSError) as err:
            self._pair_error = True
            self.report_error("input files", err)
            fill_variables(self.variable_combo, None)
            self._clear_card()
            return
        self._pair_error = False
        card = src.describe()
        fill_variables(self.variable_combo, card)
        if self.model.status.state == "error" and self.model.status.page == self.key:
            self.finish("input files", f"{Path(path).name}: {card['width']} × "
                        f"{card['height']}, not loaded yet", log=False)  # fmt: skip
        rows = dict(source_rows(card))
        for key, lab in self.card_labels.items():
            if key not in ("Config", "Preset"):
                lab.setText(rows.get(key, "—"))
        if self._shows_other_files(path, ""):
            self.thumb.set_placeholder("not loaded yet: Load hologram")
            self.thumb.set_image(None)
            self.card_labels["Config"].setText("—")

    def variable(self) -> str:
        """The variable chosen ('' = the family's own)."""
        return self.variable_combo.currentData() or ""

    def family(self) -> str:
        """The family chosen ('' = from the file's loader rules)."""
        return self.family_combo.currentData() or ""

    def _shows_other_files(self, real: str, imag: str) -> bool:
        m = self.model
        if m.hologram is None or m.real_path is None:
            return True
        loaded = (m.real_path.resolve(), m.imag_path.resolve() if m.imag_path else None)
        return (Path(real).resolve(), Path(imag).resolve() if imag else None) != loaded

    def submit(self) -> None:
        """Enter in a file field: load the pair (or the one file); with a part still empty,
        go to it."""
        one = single_file(self.real_field.text(), self.imag_field.text())
        for f in (self.real_field,) if one else (self.real_field, self.imag_field):
            if not f.text():
                f.edit.setFocus()
                return
        QTimer.singleShot(0, self._submit_checked)  # after the field's editingFinished

    def _submit_checked(self) -> None:
        if self._pair_error:  # the header check has said what is wrong: no doomed load
            return
        named = self._named_files()
        if self._loading is not None:  # the files named now win, once that load is done
            self._load_again = named != self._loading_files
            return
        m = self.model
        loaded = tuple(str(p) if p else "" for p in (m.real_path, m.imag_path))
        loaded += (str(m.config_path) if m.config_path else None,)
        if m.hologram is not None and named == loaded:
            return  # that pair is what is loaded
        self.load()

    def _named_files(self) -> tuple:
        return (self.real_field.text(), self.imag_field.text(), self.config_field.text() or None)

    def load(self) -> None:
        real, imag = self.real_field.text(), self.imag_field.text()
        one = single_file(real, imag)
        if not (real and (imag or one)):
            self.report_error(
                "load", ValueError("choose a hologram file, or both parts of an EXR pair")
            )
            return
        if self._loading is not None:
            return
        self._leave_preset_for_other_files(real)
        config = self.config_field.text() or None
        self._loading_files = self._named_files()
        names = Path(real).name if one else f"{Path(real).name} + {Path(imag).name}"
        self.begin("load", f"loading {names}…")
        self.load_button.setEnabled(False)
        w = make_job(
            load_inputs,
            real,
            None if one else imag,
            config,
            self.model.preset,
            self.model.data_dir,
            variable=self.variable() or None,
            family=self.family() or None,
            name="load",
        )
        self._loading = self.start_worker(
            w, result=self._loaded, error=self._load_failed, done=self._load_done
        )

    def _leave_preset_for_other_files(self, real: str) -> None:
        """Files that are not the preset's: the preset (its distance, config and card) no
        longer applies; the config beside the files (as ``synth`` writes it) is used."""
        preset = self.model.preset
        if preset is None:
            return
        try:
            p_real = preset.hologram_files(self.model.data_dir)[0]
        except Hol2LFDError:
            p_real = None
        if p_real is not None and Path(p_real).resolve() == Path(real).resolve():
            return
        self.log(f"{Path(real).name} is not a file of preset {preset.name}: preset left")
        old_cfg = preset.config.path
        self.model.set_preset(None)
        self.card_labels["Preset"].setText("—")
        self._show_current_preset()
        cfg = self.config_field.text()
        if not cfg or (old_cfg and Path(cfg).resolve() == Path(old_cfg).resolve()):
            beside = config_beside(real)
            self.config_field.set_text(beside or "")

    def _load_done(self) -> None:
        self._loading = None
        self.load_button.setEnabled(True)
        if self._load_again:
            self._load_again = False
            self.load()

    def _load_failed(self, err: Exception) -> None:
        self._load_done()
        self.report_error("load", err)

    def _loaded(self, out) -> None:
        self._load_done()  # idle again before anyone hears about the new hologram
        holo, cfg = out
        self.model.set_inputs(
            self.real_field.text(),
            self.imag_field.text() or None,
            self.config_field.text() or None,
            variable=self.variable(),
            family=self.family(),
        )
        self.model.set_hologram(holo, cfg)
        self._show_hologram(holo, cfg)
        h, w = holo.shape
        self.finish("load", f"loaded {holo.name}: {w} × {h} × {holo.channels}")
        self.log(f"loaded {holo!r}")
        self.settings.add_recent_pair(
            self.real_field.text(),
            self.imag_field.text(),
            self.config_field.text() or None,
            variable=self.variable(),
            family=self.family(),
        )
        self.refresh_recent()
        self.loaded.emit(holo)

    def _show_hologram(self, holo, cfg) -> None:
        h, w = holo.shape
        self._fill_card(
            name=holo.name,
            width=w,
            height=h,
            channels=holo.channels,
            pitch_m=holo.pitch,
            wavelengths_m=holo.wavelengths,
            zero_pad=cfg.zero_pad,
            source="\n".join(str(s) for s in holo.source),
        )
        kind = getattr(holo, "kind", "complex")
        self.card_labels["Family"].setText(getattr(holo, "family", "") or "not known")
        fmt = self.card_labels["Format"].text().split(",")[0]
        self.card_labels["Format"].setText(f"{fmt}, {kind} samples")
        cfg_text = (
            f"{cfg.name}: {cfg.method}, zero_pad {int(cfg.zero_pad)}, apod "
            f"{int(cfg.apod)}, clip {cfg.perc_value:g} % ({'on' if cfg.perc_clip else 'off'}), "
            f"{cfg.bit_depth} bit"
        )
        self.card_labels["Config"].setText(
            cfg_text
            if cfg.path or self.model.preset
            else cfg_text + " (NRSH defaults: no config given)"
        )
        thumb, _ = hologram_thumbnail(holo)
        self.thumb.set_image(thumb, fit=True)

    def _fill_card(self, **kw) -> None:
        rows = dict(dataset_card(**kw))
        for key, lab in self.card_labels.items():
            if key in rows:
                lab.setText(rows[key])
            elif key not in ("Config", "Preset", "Family", "Format", "Variable"):
                lab.setText("—")

    def _clear_card(self) -> None:
        for key, lab in self.card_labels.items():
            if key != "Preset":
                lab.setText("—")
        self.thumb.set_image(None)

    def open_files(self) -> None:
        """Ctrl+O: pick a hologram file, or an EXR real part: the imaginary part named like
        it is taken (else asked for), so the pair always matches."""
        before = self.real_field.text()
        self.real_field.browse()
        real = self.real_field.text()
        if not real or real == before and self.imag_field.text():
            return
        if single_file(real, ""):
            self.set_files(real, "")  # one hologram file: no second part to ask for
            return
        other = partner(real)
        if other is not None:
            self.set_files(real, other)
        else:
            self.imag_field.set_text("")
            self.imag_field.browse()

    def save_settings(self) -> None:
        self.settings.set(
            "input/last",
            {
                "real": self.real_field.text(),
                "imag": self.imag_field.text(),
                "config": self.config_field.text(),
            },
        )
        self.settings.set("data/dir", self.data_dir_field.text())

"""Case input: a TOML case or an SPHysics 2-D deck, told apart by their content, with the
command line's ``--set key=value`` overrides applied."""
from __future__ import annotations

from pathlib import Path

from .case import case_from_text, dict_with_overrides
from .deck import looks_like_deck, read_deck
from .errors import InputError
from .legacy import deck_to_dict


def load_any_case(path: str | Path, overrides: list[str] | None = None):
    """A TOML case or an SPHysics deck (decided by content), with --set overrides."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror})", str(p)) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    if looks_like_deck(text):
        return dict_with_overrides(deck_to_dict(read_deck(p)), str(p), overrides)
    if "\x00" in text:
        raise InputError("not a text file", str(p))
    return case_from_text(text, str(p), overrides)

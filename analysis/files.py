"""Writing the analysis's text outputs (tables in three formats, the report)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["save_figure", "write_texts"]


def write_texts(out_dir: Path, texts: dict[str, str]) -> list[Path]:
    """Write each ``name: text`` into ``out_dir`` (created if needed); the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in texts.items():
        path = out_dir / name
        path.write_text(text)
        paths.append(path)
    return paths


def save_figure(fig, out_base: Path, dpi: int = 150) -> list[Path]:
    """``out_base.png`` and ``out_base.pdf`` of a matplotlib figure; the paths written."""
    out_base = Path(out_base)
    out_base.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = out_base.with_name(out_base.name + f".{ext}")
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths

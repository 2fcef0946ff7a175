"""Report figures and their links: PNGs written and freed, markdown image lines (runs and dynos)."""
from __future__ import annotations

from pathlib import Path


def save_figure(fig, path: Path) -> Path:
    """Write a report figure as PNG and free it (reports make many)."""
    import matplotlib.pyplot as plt
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def image_links(images: list[Path], rel_to: Path | None) -> list[str]:
    """Markdown image lines, relative to `rel_to` (the report's folder) where an image lies below it."""
    out = []
    for p in images:
        rel = Path(p)
        if rel_to is not None:
            try:
                rel = Path(p).resolve().relative_to(Path(rel_to).resolve())
            except ValueError:
                pass
        out.append(f"![{Path(p).stem}]({rel.as_posix()})")
    return out

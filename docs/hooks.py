"""mkdocs hook: files that live outside docs/ become part of the site, at their repository paths.

The experiments' write-ups, figures, scripts and the executed notebook stay beside the scripts
that produce them (``experiments/``), and the reference data's provenance inside the package, so
that they read on GitHub where they are. This hook adds them to the site under the same paths
(``experiments/young_1_3.md`` -> ``experiments/young_1_3/``), so a page can be in the nav and a
link can be checked.

A page in ``docs/`` links to them as GitHub resolves a link, relative to the file on disk
(``../experiments/young_1_3.md`` from ``docs/experiments.md``); that path leaves the docs folder,
so the hook rewrites each such link to the same file's place in the site before mkdocs reads
the page. Only links that land on a file of the site are rewritten: any other link is left as
written, so mkdocs still reports it when it is broken.

The pages are written for GitHub's Markdown, where a list may start right after a paragraph
line; Python-Markdown needs a blank line there, so the hook adds one (and nothing else). The
docstrings name objects Sphinx's way (``:func:`name```); the API pages show the name alone.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parent.parent

#: Repository folder -> the file patterns of it that go into the site (folders below included).
MOUNTS = {
    "experiments": ("*.md", "*.png", "*.ipynb", "*.py", "*.json", "*.toml"),
    "geyer_env/reference": ("PROVENANCE.md",),
}

# an inline link or image target: ](target) or ](target "title"); the target has no spaces
_LINK = re.compile(r"(\]\()([^)\s]+)((?:\s+\"[^\"]*\")?\))")
_FENCE = re.compile(r"^\s*(```|~~~)")
_ROLE = re.compile(r":(?:class|data|func|meth|mod|attr|exc|obj):(?=<code>)")  # in the HTML
_ITEM = re.compile(r"^ {0,3}([*+-]|1[.)]) +\S")  # a list item that may interrupt a paragraph


def _mounted_files() -> list[Path]:
    found = []
    for folder, patterns in MOUNTS.items():
        base = ROOT / folder
        for pattern in patterns:
            for path in sorted(base.rglob(pattern)):
                if path.is_file() and "__pycache__" not in path.parts:
                    found.append(path)
    return found


@event_priority(100)  # before the plugins (mkdocs-jupyter picks up the mounted notebook)
def on_files(files: Files, config) -> Files:
    for path in _mounted_files():
        uri = path.relative_to(ROOT).as_posix()
        if files.get_file_from_path(uri) is None:
            # src_dir = the repository: the file's source path is ROOT/uri, as for docs/ files
            files.append(File(uri, src_dir=str(ROOT), dest_dir=config["site_dir"],
                              use_directory_urls=config["use_directory_urls"]))
    return files


def _site_uri(path: Path, docs_dir: Path, files: Files) -> str | None:
    """The site's source URI of a file on disk, or None where the site does not have it."""
    for base in (docs_dir, ROOT):
        try:
            uri = path.relative_to(base).as_posix()
        except ValueError:
            continue
        if files.get_file_from_path(uri) is not None:
            return uri
    return None


def _rewrite(target: str, page_file: File, docs_dir: Path, files: Files) -> str:
    if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:|^/|^#", target):
        return target  # a URL, an absolute path or an anchor of the same page
    path_part, sep, anchor = target.partition("#")
    if not path_part:
        return target
    real = (Path(page_file.abs_src_path).parent / path_part).resolve()
    uri = _site_uri(real, docs_dir, files)
    if uri is None:
        return target
    here = posixpath.dirname(page_file.src_uri)
    return posixpath.relpath(uri, here or ".") + sep + anchor


def on_page_markdown(markdown: str, page, config, files: Files) -> str:
    docs_dir = Path(config["docs_dir"]).resolve()
    out: list[str] = []
    in_fence = in_list = loose = False
    prev = ""
    for line in markdown.split("\n"):
        if _FENCE.match(line):
            if in_list and not prev.strip():
                loose = True  # a code block inside the item, after a blank line
            in_fence = not in_fence
        elif not in_fence:
            line = _LINK.sub(
                lambda m: m.group(1) + _rewrite(m.group(2), page.file, docs_dir, files)
                + m.group(3), line)
            if _ITEM.match(line):
                if prev.strip() and not prev.lstrip().startswith(("#", "|")) and (
                        not in_list or loose):
                    # the list interrupts a paragraph, or follows an item of several blocks:
                    # GitHub starts a (new) item there, Python-Markdown only after a blank line
                    out.append("")
                in_list, loose = True, False
            elif line.strip() and not prev.strip():
                if line.startswith((" ", "\t")):
                    loose = in_list  # a further block of the same item
                else:
                    in_list = False  # a new block, not indented: the list ended
        out.append(line)
        prev = line
    return "\n".join(out)


def on_page_content(html: str, page, config, files: Files) -> str:
    return _ROLE.sub("", html)

"""No import cycle in backend/ilcrc: every import counts, at module level, inside a function or under
TYPE_CHECKING (grimp's graph, the one import-linter checks the layers on, reads them all).

    .venv/bin/python scripts/import_cycles.py            # the checkout's backend/
    .venv/bin/python scripts/import_cycles.py OTHER/backend   # another tree, e.g. an old commit's

Prints the modules and imports read and exits 0, or prints each cycle (its modules and the imports that
close it, with their lines) and exits 1. A lazy import of a heavy optional dependency closes no cycle
inside the package, so it is no concern here.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[1]


def cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iteratively)."""
    modules = sorted(graph.modules)
    edges = {m: sorted(graph.find_modules_directly_imported_by(m) & graph.modules) for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for start in modules:
        if start in index:
            continue
        work = [(start, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = len(index)
                stack.append(node)
                on_stack.add(node)
            for j in range(i, len(edges[node])):
                nxt = edges[node][j]
                if nxt not in index:
                    work += [(node, j + 1), (nxt, 0)]
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                if low[node] == index[node]:
                    component = []
                    while True:
                        top = stack.pop()
                        on_stack.discard(top)
                        component.append(top)
                        if top == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", nargs="?", type=Path, default=ROOT / "backend", help="the folder holding ilcrc/")
    args = parser.parse_args()
    sys.path.insert(0, str(args.source.resolve()))
    graph = grimp.build_graph("ilcrc", cache_dir=None)
    imports = sum(len(graph.find_modules_directly_imported_by(m)) for m in graph.modules)
    found = cycles(graph)
    if not found:
        print(f"no import cycle: {len(graph.modules)} modules, {imports} imports between them")
        return 0
    for component in found:
        print(f"a cycle of {len(component)} modules:")
        for importer in component:
            for imported in sorted(graph.find_modules_directly_imported_by(importer) & set(component)):
                for detail in graph.get_import_details(importer=importer, imported=imported):
                    print(f"  {importer}:{detail['line_number']}  {detail['line_contents']}")
    return 1


if __name__ == "__main__":
    sys.exit(main())

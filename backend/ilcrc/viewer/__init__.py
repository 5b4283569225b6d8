"""The viser 3D view: the gantry performing any trial of any finished run (docs/api.md, "Viewer").

    handle = start_viewer(source, host="127.0.0.1", port=8080)
    ...
    handle.stop()

`source` is any `RunSource` (the service's store, or `ResultSource` over engine results).
"""

from .link import page_url
from .server import ViewerHandle, start_viewer
from .source import ResultSource, RunSource

__all__ = ["ResultSource", "RunSource", "ViewerHandle", "page_url", "start_viewer"]

"""/api/viewer/tabs/{tab}: one trial control shared by a dashboard page and its embedded 3D view.

The page names its view by the token in the view's websocket path (`/tab/TOKEN`, viewer/link.py). The
view and the page are different origins, so they meet here, in the process that runs both: `PUT` shows
another trial (or run) in the open view over its websocket, without reloading it; `GET` says what the view
shows and `moves`, how often its own Trial slider chose a trial, so that the page follows when that grows
(`open: false` while the page has no view open: the viewer is off, or the view has not connected yet, which
the page asks about every half second; `PUT` answers that case with 404).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

from fastapi import APIRouter, Path, Request
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel, Field

from ..deps import MAX_ID
from ..errors import NotFound
from ..schemas import _Body

if TYPE_CHECKING:  # the viewer (viser) is imported only when the service starts it
    from ...viewer.session import Session

__all__ = ["router"]

router = APIRouter(prefix="/viewer/tabs", tags=["viewer"])

Tab = Annotated[str, Path(pattern=r"^[A-Za-z0-9_-]{1,32}$", description="the page's token in its view's URL")]


class TabMove(_Body):
    """PUT /api/viewer/tabs/{tab}."""

    run: Annotated[int, Field(ge=1, le=MAX_ID)]
    trial: Annotated[int, Field(ge=1, le=MAX_ID)]


class TabCamera(BaseModel):
    """The camera as the view's browser last reported it (scene metres; fov vertical, radians)."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float


class TabView(BaseModel):
    open: bool
    view: int | None = None
    """The open view's id (a reloaded view is another one, whose `moves` start again at 0)."""
    run: int | None = None
    trial: int | None = None
    moves: int = 0
    playing: bool | None = None
    """Whether the view plays its trial (false: paused, as a view opened with `play=0` starts)."""
    camera: TabCamera | None = None


def _session(request: Request, tab: str) -> Session | None:
    viewer = request.app.state.viewer
    return None if viewer is None else viewer.tab(tab)


def _view(session: Session | None) -> TabView:
    shown = None if session is None else session.shown()
    if session is None or shown is None:
        return TabView(open=False)
    camera = session.client.camera
    return TabView(
        open=True,
        view=session.client.client_id,
        run=shown[0],
        trial=shown[1],
        moves=session.moves,
        playing=session.clock.playing,
        camera=TabCamera(
            position=tuple(camera.position.tolist()),
            look_at=tuple(camera.look_at.tolist()),
            up=tuple(camera.up_direction.tolist()),
            fov=float(camera.fov),
        ),
    )


@router.get("/{tab}")
async def read_tab(tab: Tab, request: Request) -> TabView:
    """The run and trial the page's view shows, and how often its own slider moved (`open: false`: none)."""
    return _view(_session(request, tab))


@router.put("/{tab}")
async def move_tab(tab: Tab, body: TabMove, request: Request) -> TabView:
    """Show trial `trial` of run `run` in the page's open view (404 if none is open, or it cannot: no such
    finished run or trial)."""
    session = _session(request, tab)
    if session is None:
        raise NotFound(f"no 3D view is open for page {tab}")
    await run_in_threadpool(session.show, body.run, body.trial)
    view = _view(session)
    if (view.run, view.trial) != (body.run, body.trial):
        raise NotFound(f"the 3D view cannot show trial {body.trial} of run {body.run}")
    return view

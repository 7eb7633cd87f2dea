"""The traversability pipeline: frames and proprioception in; a map and causal samples out.

It wires, without any simulator import (paper, Fig. 2):

* ``on_frame(frame)``: backbone -> patch descriptors; patch footprints (4 corners at the
  patch's median depth) -> association history (5 cm lattice) and, when a model is
  deployed, regressor -> normalised property scores and epistemic variances -> the
  robot-centred map (moment aggregation + EMA, Sec. III-E);
* ``on_proprio(sample)``: contact tracker -> at each liftoff a :class:`ContactOutcome`;
  accepted outcomes are associated with the newest prior frame covering the touchdown cell
  (Eq. paper_causal_sample) and returned as :class:`CausalSample` objects for a dataset or a
  continual learner.

A frame is anything with ``stamp_s``, ``rgb``, ``depth_m``, ``K`` and ``T_odom_cam``
(e.g. ``envs.go2.camera.CameraFrame`` or a real robot's message converted to arrays).
The deployed model may be swapped at any time with :meth:`set_model` (the continual
learner does so when a candidate is promoted).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import ContactOutcome, ContactTracker, ContactTrackerConfig
from traversability.mapping.gridmap import GridMapConfig, TraversabilityGridMap
from traversability.perception.association import AssociationConfig, AssociationHistory
from traversability.perception.footprints import deproject_patch_corners


class FrameLike(Protocol):
    stamp_s: float
    rgb: np.ndarray
    depth_m: np.ndarray
    K: np.ndarray
    T_odom_cam: np.ndarray


class ScoreModel(Protocol):
    """What the map needs of a model. A model may also have ``inputs(descriptors, distance_m)``
    (:meth:`traversability.learning.regressor.TraversabilityModel.inputs`): the pipeline then
    scores ``inputs(descriptors, view distances)``, e.g. with the distance as one more column."""

    def predict_scores(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def check_model_fits(backbone: Any, model: Any) -> None:
    """Refuse, in one line, a model whose descriptor width differs from the backbone's."""
    got = getattr(backbone, "descriptor_dim", None)
    cfg = getattr(model, "config", None)
    want = getattr(cfg, "descriptor_dim", None)
    if got is None or want is None or int(got) == int(want):
        return
    extra = " plus the view distance (regressor.distance_input)" if getattr(cfg, "distance_input", False) else ""
    raise ValueError(f"the model takes {want}-d descriptors{extra}; the backbone gives {got}-d descriptors")


@dataclass(frozen=True)
class PipelineConfig:
    """``min_depth_m`` / ``max_depth_m``: depths a patch footprint may use (DESIGN.md 0.1-8 m).

    ``map_max_range_m``: patches whose footprint centre lies farther than this (horizontally)
    from the camera are not written into the map (they still enter the association
    history). ``None`` maps every valid patch, as the paper does; a finite range keeps
    distant views, which contacts never supervise (association picks the newest, hence
    nearest, view), from initialising cells that a closer view will see later.

    ``association_views``: how many pre-touchdown views of the touchdown cell become samples
    (newest first). 1 is the paper's rule; more pairs each contact with earlier, farther
    views too, so the regressor also learns how terrain looks from the distances the map
    is built from. All views of one contact share its touchdown stamp, so the grouped split
    keeps them together.
    """

    association: AssociationConfig = AssociationConfig()
    contacts: ContactTrackerConfig = ContactTrackerConfig()
    map: GridMapConfig = GridMapConfig()
    min_depth_m: float = 0.1
    max_depth_m: float = 8.0
    map_max_range_m: float | None = None
    association_views: int = 1
    outcome_history: int = 1000  #: how many recent contact outcomes ``pipeline.outcomes`` keeps


@dataclass(frozen=True)
class CausalSample:
    """One training sample: a pre-contact descriptor and the contact's outcome."""

    descriptor: np.ndarray
    y: np.ndarray
    c: np.ndarray
    touchdown_s: float
    frame_stamp_s: float
    foot: int
    x: float
    y_pos: float
    outcome: ContactOutcome = field(repr=False)
    view_distance_m: float = float("nan")  #: camera-to-patch planar distance of the view (m)


@dataclass
class PipelineStats:
    frames: int = 0
    contacts: int = 0
    rejected: int = 0
    unassociated: int = 0
    samples: int = 0
    frame_ms: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        ms = np.asarray(self.frame_ms) if self.frame_ms else np.zeros(1)
        return {
            "frames": self.frames,
            "contacts": self.contacts,
            "rejected": self.rejected,
            "unassociated": self.unassociated,
            "samples": self.samples,
            "ms_per_frame": float(np.median(ms)),
            "ms_per_frame_p90": float(np.percentile(ms, 90)),
        }


class TraversabilityPipeline:
    """Backbone + association + deployed regressor + scoring + map + contact tracker."""

    def __init__(
        self,
        backbone: Callable[[np.ndarray], Any] | None,
        model: ScoreModel | None = None,
        config: PipelineConfig = PipelineConfig(),
        robot_mass_kg: float | None = None,
        realised_grf: Any = None,
    ) -> None:
        """``backbone`` may be None for a run without camera frames; ``realised_grf`` (a
        ``traversability.contacts.grf_realised.LegDynamicsGrf``) goes to the contact tracker."""
        check_model_fits(backbone, model)
        self.backbone = backbone
        self.config = config
        self.model = model
        self.association = AssociationHistory(config.association)
        tracker_kwargs = {} if robot_mass_kg is None else {"robot_mass_kg": robot_mass_kg}
        self.tracker = ContactTracker(config.contacts, realised_grf=realised_grf, **tracker_kwargs)
        self.map = TraversabilityGridMap(config.map)
        self.stats = PipelineStats()
        #: the most recent contact outcomes (bounded; subscribe to ``on_outcome`` to see every one)
        self.outcomes: deque[ContactOutcome] = deque(maxlen=config.outcome_history)
        self.on_map_update: list[Callable[[TraversabilityGridMap], None]] = []
        #: called with every contact outcome (accepted or rejected) as it completes
        self.on_outcome: list[Callable[[ContactOutcome], None]] = []

    def reset(self) -> None:
        """Start a new episode: the contact tracker restarts, so no stance straddles the cut
        (a fall, a teleport), and the outcome history empties. Map and association history stay."""
        self.tracker.reset()
        self.outcomes.clear()

    def set_model(self, model: ScoreModel | None) -> None:
        """Deploy ``model`` for the next frames (thread-safe: a single reference swap)."""
        check_model_fits(self.backbone, model)
        self.model = model

    def on_frame(self, frame: FrameLike, robot_xy: tuple[float, float] | None = None) -> int:
        """Process one camera frame; returns the number of map cells it updated.

        ``robot_xy`` re-centres the robot-centred map (defaults to the camera position).
        """
        t0 = time.perf_counter()
        grid = self.backbone(frame.rgb)
        feats = grid.features.reshape(-1, grid.features.shape[-1])
        corners, valid = deproject_patch_corners(
            frame.depth_m, frame.K, frame.T_odom_cam, grid.patch_grid, self.config.min_depth_m, self.config.max_depth_m
        )
        self.association.add_frame(frame.stamp_s, corners, feats, valid, camera_xy=frame.T_odom_cam[:2, 3])
        updated = 0
        model = self.model
        if model is not None:
            centre = robot_xy if robot_xy is not None else frame.T_odom_cam[:2, 3]
            self.map.recenter(float(centre[0]), float(centre[1]))
            use = valid
            centre_xy = corners[:, :, :2].mean(axis=1)  # NaN for invalid patches, excluded below
            dist = np.hypot(*(centre_xy - frame.T_odom_cam[:2, 3]).T)
            if self.config.map_max_range_m is not None:
                use = valid & (dist <= self.config.map_max_range_m)
            idx = np.nonzero(use)[0]
            if idx.size:
                inputs = getattr(model, "inputs", None)
                X = feats[idx] if inputs is None else inputs(feats[idx], dist[idx])
                mean, var = model.predict_scores(X)
                updated = self.map.integrate_frame(corners[idx, :, :2], mean, var, frame.stamp_s, distance_m=dist[idx])
            for hook in self.on_map_update:
                hook(self.map)
        self.stats.frames += 1
        self.stats.frame_ms.append(1000.0 * (time.perf_counter() - t0))
        return int(updated)

    def on_proprio(self, sample: ProprioSample) -> list[CausalSample]:
        """Feed one proprioceptive sample; return the causal samples completed at it."""
        out: list[CausalSample] = []
        for oc in self.tracker.update(sample):
            self.stats.contacts += 1
            self.outcomes.append(oc)
            for hook in self.on_outcome:
                hook(oc)
            if oc.rejected:
                self.stats.rejected += 1
                continue
            x, y = float(oc.touchdown_pos_odom[0]), float(oc.touchdown_pos_odom[1])
            matches = self.association.lookup_views(x, y, oc.touchdown_s, self.config.association_views)
            if not matches:
                self.stats.unassociated += 1
                continue
            for match in matches:
                out.append(
                    CausalSample(
                        descriptor=match.descriptor,
                        y=np.asarray(oc.y),
                        c=np.asarray(oc.c),
                        touchdown_s=oc.touchdown_s,
                        frame_stamp_s=match.frame_stamp_s,
                        foot=oc.foot,
                        x=x,
                        y_pos=y,
                        outcome=oc,
                        view_distance_m=match.view_distance_m,
                    )
                )
        self.stats.samples += len(out)
        return out

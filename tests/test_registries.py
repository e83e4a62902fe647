"""Every choice the scenario offers for a model seam is a registered one, and back: the names in
the scenario's schema are exactly the registries' keys (so that a new law or foundation is
registered once and cannot be offered but unbuildable)."""

from __future__ import annotations

from typing import get_args

import pytest

from vtsafety.config.scenario import Contact, Track
from vtsafety.contact import CREEP_MODELS, GEOMETRY_MODES, NORMAL_MODELS
from vtsafety.track import FOUNDATIONS, TRACK_MODELS


@pytest.mark.parametrize("section, field, registry", [
    (Contact, "normal_model", NORMAL_MODELS), (Contact, "creep_model", CREEP_MODELS),
    (Contact, "geometry", GEOMETRY_MODES), (Track, "model", TRACK_MODELS)])
def test_the_scenario_offers_exactly_the_registered_choices(section, field, registry):
    assert set(get_args(section.model_fields[field].annotation)) == set(registry)


def test_registered_codes_are_distinct_and_every_track_model_names_a_foundation():
    for registry in (NORMAL_MODELS, CREEP_MODELS, GEOMETRY_MODES, FOUNDATIONS):
        assert len(set(registry.values())) == len(registry)
    assert {f for f in TRACK_MODELS.values() if f is not None} <= set(FOUNDATIONS)

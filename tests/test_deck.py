"""Decks: the stored small deck, seeds and template rendering (no solver needed)."""

import os
from pathlib import Path

import jinja2
import pytest

from liggghts_flume.deck import is_prime, prime_seed, render
from liggghts_flume.experiments.flume import write_flume_inputs

from .flume_cases import reduced_scenario


@pytest.mark.parametrize("deck_file, stored_name", [("in.liggghts", "reduced_flume.in"),
                                                    ("settle.in", "reduced_flume_settle.in")])
def test_stored_small_deck_is_unchanged(tmp_path, deck_file, stored_name):
    """The release and settle decks of the reduced case, compared with tests/data/.

    After an intended change: UPDATE_DECKS=1 pytest tests/test_deck.py -k stored
    """
    from liggghts_flume.contact import ContactModel

    # Table 6 explicitly, so a new calibration does not change the stored deck
    write_flume_inputs(reduced_scenario(contact=ContactModel()), tmp_path)
    deck = (tmp_path / deck_file).read_text()
    stored = Path(__file__).parent / "data" / stored_name
    if os.environ.get("UPDATE_DECKS"):
        stored.write_text(deck)
    assert deck == stored.read_text()


@pytest.mark.parametrize("deck_file, stored_name", [
    ("in.liggghts", "reduced_flume_spheres.in"), ("settle.in", "reduced_flume_spheres_settle.in")])
def test_the_spheres_deck_is_the_one_before_the_stone_shapes(tmp_path, deck_file, stored_name):
    """Issue 26 changed the clumps' default shapes, not the spheres: the reduced case's
    spheres decks as main at ac41202 wrote them (stored then; never regenerate this one)."""
    from liggghts_flume.contact import ContactModel

    write_flume_inputs(reduced_scenario(shape="spheres", contact=ContactModel()), tmp_path)
    stored = Path(__file__).parent / "data" / stored_name
    assert (tmp_path / deck_file).read_text() == stored.read_text()


def test_spheres_and_rounded_clumps_keep_their_run_keys():
    """Their keys hold no stone shape (the parameters of the runs made before issue 26; a
    moved code digest over the same inputs is RunStore.same_inputs', test_runstore)."""
    from liggghts_flume.experiments.flume import run_key

    for s in (reduced_scenario(shape="spheres"), reduced_scenario(stone_shape="rounded-v1")):
        assert "stone_shape" not in run_key(s)
        assert run_key(s)["spheres_per_clump"] == 12
    faceted = run_key(reduced_scenario(stone_shape={"vertices": 12}, spheres_per_clump=24,
                                       contact=__import__("liggghts_flume.contact").contact.ContactModel()))
    assert faceted["stone_shape"]["vertices"] == 12 and faceted["spheres_per_clump"] == 24


def test_the_settle_deck_is_the_same_at_every_wall_offset(tmp_path):
    """Settle once, release many: the settle deck and every file it reads do not depend on
    the wall offset (so the four offsets share one settled state), and it declares only the
    release box's parts (a downstream mesh in the restart would override the release's STL)."""
    import dataclasses

    from liggghts_flume.experiments.settle import settle_params

    keys, base = [], reduced_scenario()
    for k, x in enumerate((0.0, 0.25, 0.4)):
        s = base.replace(flume=dataclasses.replace(base.flume, wall_offset_m=x))
        write_flume_inputs(s, tmp_path / str(k))
        keys.append(settle_params(tmp_path / str(k), "LIGGGHTS-PUBLIC 3.8.0"))
    assert keys[0] == keys[1] == keys[2]
    settle = (tmp_path / "0" / "settle.in").read_text()
    meshes = [ln.split()[1] for ln in settle.splitlines() if "mesh/surface" in ln]
    assert meshes == ["bed", "sheet", "sidewalls", "box", "door"]
    assert "write_restart   settled.restart" in settle
    release = (tmp_path / "0" / "in.liggghts").read_text()
    assert "read_restart    ${settled_restart}" in release and "insert/pack" not in release
    other = base.replace(seed=4)
    write_flume_inputs(other, tmp_path / "seed4")
    assert settle_params(tmp_path / "seed4", "LIGGGHTS-PUBLIC 3.8.0") != keys[0]


def test_seeds_are_distinct_primes_above_10000():
    seeds = {prime_seed(1, kind, k) for kind in (1, 2, 3) for k in range(1, 13)}
    assert len(seeds) == 36
    assert all(s > 10000 and is_prime(s) for s in seeds)
    assert prime_seed(1, 1, 1) == prime_seed(1, 1, 1) != prime_seed(2, 1, 1)


def test_a_missing_template_value_is_an_error():
    with pytest.raises(jinja2.UndefinedError):
        render("flume.in.j2", title="x")


def test_deck_carries_the_contact_parameters(tmp_path):
    from liggghts_flume.contact import ContactModel

    scenario = reduced_scenario(contact=ContactModel(friction=0.5, restitution=0.25))
    write_flume_inputs(scenario, tmp_path)
    deck = (tmp_path / "in.liggghts").read_text()
    assert "coefficientFriction peratomtypepair 9 " + " ".join(["0.5"] * 81) in deck
    assert "coefficientRestitution peratomtypepair 9 " + " ".join(["0.25"] * 81) in deck
    assert "limitForce on" in deck
    for name in scenario.flume.part_names:
        assert (tmp_path / "meshes" / f"{name}.stl").exists()
        assert f"file meshes/{name}.stl" in deck


def test_spheres_deck_uses_plain_spheres(tmp_path):
    facts = write_flume_inputs(reduced_scenario(shape="spheres"), tmp_path)
    deck = (tmp_path / "in.liggghts").read_text()
    settle = (tmp_path / "settle.in").read_text()
    assert "particletemplate/sphere" in settle and "fix             integrate all nve/sphere" in deck
    for text in (deck, settle):
        assert "multisphere" not in text.replace("ke/multisphere", "")
    assert facts["n_spheres_expected"] == facts["n_stones_expected"] == 6


def test_every_surface_is_a_material_of_its_own(tmp_path):
    """Types 2-9 = contact.SURFACES (sheet, bed, side walls, box and door, run-out floor,
    landing pads, wall pad, frame); a surface's friction or restitution reaches only its
    stone-type pair of the matrix, the others keep the flume surface's value."""
    from liggghts_flume.contact import SURFACES, ContactModel

    write_flume_inputs(reduced_scenario(contact=ContactModel(
        runout_friction=0.9, runout_restitution=0.1, wall_pad_friction=0.15,
        landing_pads_restitution=0.2)), tmp_path)
    deck = (tmp_path / "in.liggghts").read_text()
    assert "create_box      9 domain" in (tmp_path / "settle.in").read_text()
    lines = {ln.split()[1]: ln.split() for ln in deck.splitlines() if ln.startswith("fix")}
    mesh_type = {ln.split()[1]: ln.split()[ln.split().index("type") + 1]
                 for ln in deck.splitlines() if "mesh/surface" in ln}
    t = {s: str(2 + i) for i, s in enumerate(SURFACES)}
    assert mesh_type["runout_base"] == t["runout"] and mesh_type["wall_pad"] == t["wall_pad"]
    assert mesh_type["sheet"] == t["sheet"] and mesh_type["door"] == mesh_type["box"] == t["box"]
    assert mesh_type["wall"] == mesh_type["end_wall"] == t["frame"]
    assert all(mesh_type[p] == t["landing_pads"] for p in mesh_type if p.startswith("base_pad"))
    mu = lines["m4"][lines["m4"].index("peratomtypepair") + 2:]
    e = lines["m3"][lines["m3"].index("peratomtypepair") + 2:]
    assert len(mu) == 81
    k = {s: int(t[s]) - 1 for s in SURFACES}          # column of stone-surface pair in row 0
    assert mu[k["runout"]] == mu[9 * k["runout"]] == "0.9" and mu[k["landing_pads"]] == "0.38"
    assert mu[k["wall_pad"]] == "0.15" and mu[k["sheet"]] == mu[k["frame"]] == "0.38"
    assert e[k["runout"]] == "0.1" and e[k["landing_pads"]] == "0.2" and e[k["sheet"]] != "0.1"


def test_law_rolling_model_and_pad_stiffness_reach_the_deck(tmp_path):
    """hertz in the pair style and the mesh walls alike; epsd3 with its spring and dashpot;
    a softer wall pad lowers only the wall pad's atom type's Young's modulus."""
    from liggghts_flume.contact import SURFACES, ContactModel

    c = ContactModel(normal_law="hertz", rolling_friction=0.3, rolling_model="epsd3",
                     wall_pad_modulus_ratio=0.2)
    write_flume_inputs(reduced_scenario(contact=c), tmp_path)
    deck = (tmp_path / "in.liggghts").read_text()
    assert "pair_style      gran model hertz tangential history rolling_friction epsd3" in deck
    assert "wall/gran model hertz tangential history rolling_friction epsd3 mesh" in deck
    assert "rollingStiffness scalar 2.25" in deck
    assert "coefficientRollingViscousDamping peratomtypepair 9 " + " ".join(["0.3"] * 81) in deck
    y = next(ln for ln in deck.splitlines() if "youngsModulus" in ln).split()[-9:]
    pad = 1 + SURFACES.index("wall_pad")
    assert all(v == y[0] for i, v in enumerate(y) if i != pad) and y[pad] != y[0]
    assert float(y[pad]) == pytest.approx(float(y[0]) * 0.2 / 1.8, rel=1e-9)

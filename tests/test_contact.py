import math

import pytest

from liggghts_flume.contact import (ContactModel, cor_from_damping_ratio, damping_ratio_from_cor,
                                    hooke_kn, pfc_kn_ball_facet)
from liggghts_flume.errors import FlumeInputError


def test_eq19_known_values():
    assert cor_from_damping_ratio(0.0) == 1.0
    # beta = 0.28 (Table 6) -> e = exp(-0.28 pi / sqrt(1 - 0.0784))
    assert cor_from_damping_ratio(0.28) == pytest.approx(math.exp(-0.28 * math.pi / math.sqrt(0.9216)))
    assert cor_from_damping_ratio(0.28) == pytest.approx(0.400, abs=5e-4)


@pytest.mark.parametrize("beta", [0.01, 0.1, 0.28, 0.5, 0.9])
def test_eq19_round_trip(beta):
    assert damping_ratio_from_cor(cor_from_damping_ratio(beta)) == pytest.approx(beta, rel=1e-12)


def test_eq19_matches_a_damped_oscillator_integrated_numerically():
    # m x'' + c x' + k x = 0 from x = 0, x' = -v0 until x returns to 0: e = |x'|/v0
    m, k, beta, v0 = 0.1, 1e6, 0.28, 1.0
    c = 2 * beta * math.sqrt(k * m)
    x, v, dt = 0.0, -v0, 1e-8
    while True:
        a = -(c * v + k * x) / m
        v += a * dt
        x += v * dt
        if x >= 0.0 and v > 0:
            break
    assert v / v0 == pytest.approx(cor_from_damping_ratio(beta), rel=2e-3)


def test_pfc_mapping_reproduces_pfc_stiffness_for_the_reference_contact():
    c = ContactModel()
    target = pfc_kn_ball_facet(c.reference_radius_m, c.effective_modulus_pa)
    assert c.kn(c.reference_radius_m, c.reference_mass_kg) == pytest.approx(target, rel=1e-9)
    assert target == pytest.approx(math.pi * 0.024 * 400e6)


def test_the_two_stiffness_mappings_differ_by_about_ten():
    pfc = ContactModel(stiffness_mapping="pfc_deformability")
    hertz = ContactModel(stiffness_mapping="hertz_equivalent")
    r, m = pfc.reference_radius_m, pfc.reference_mass_kg
    assert 8 < pfc.kn(r, m) / hertz.kn(r, m) < 25
    # hertz_equivalent: E* = 400 MPa is Hertz's Y* = E / (2 (1 - nu^2)) of two equal materials
    assert hertz.youngs_modulus_pa == pytest.approx(2 * (1 - 0.25 ** 2) * 400e6)


def test_hooke_kn_formula():
    # LIGGGHTS normal_model_hooke.h, evaluated by hand for Y* = 1e9, R* = 0.01, m* = 0.1, v = 1
    s = math.sqrt(0.01)
    expected = 16 / 15 * s * 1e9 * (15 * 0.1 / (16 * s * 1e9)) ** 0.2
    assert hooke_kn(1e9, 0.01, 0.1, 1.0) == pytest.approx(expected)


def test_timestep_resolves_the_contact():
    c = ContactModel()
    dt = c.timestep_s(0.01, 0.03)
    assert dt == pytest.approx(c.contact_time_s(0.005, 0.015) / c.timestep_safety)
    assert 1e-7 < dt < 1e-4


def test_restitution_input_defaults_to_eq19_of_the_damping_ratio():
    assert ContactModel().restitution_input == pytest.approx(cor_from_damping_ratio(0.28))
    assert ContactModel(restitution=0.2).restitution_input == 0.2
    assert ContactModel(restitution=0.2).wall_restitution_input == 0.2


@pytest.mark.parametrize("field,value", [
    ("friction", 0.0), ("friction", -0.1), ("damping_ratio", -0.1), ("damping_ratio", 1.0),
    ("restitution", 0.0), ("restitution", 1.5), ("density_kg_m3", -2600),
    ("stiffness_mapping", "pfc"), ("effective_modulus_pa", float("nan")),
    ("timestep_safety", 1.0),
])
def test_bad_contact_input_names_the_parameter(field, value):
    with pytest.raises(FlumeInputError) as err:
        ContactModel(**{field: value})
    assert field in str(err.value) and repr(value) in str(err.value)


def test_hertz_keeps_the_mapped_modulus_and_resolves_its_shorter_contacts():
    from liggghts_flume.contact import HERTZ_TIMESTEP_VELOCITY_M_S, hertz_contact_time_s

    hooke, hertz = ContactModel(), ContactModel(normal_law="hertz")
    assert hertz.youngs_effective_pa == hooke.youngs_effective_pa
    r, m = 0.01, 0.03
    # hooke's kn gives Hertz's undamped peak overlap at v_c, so Hertz's contact at v_c lasts
    # 2.94/pi of hooke's; the time step is taken at the fastest impacts instead
    t_vc = hertz_contact_time_s(hooke.youngs_effective_pa, r, m, hooke.characteristic_velocity_m_s)
    t_lin = math.pi * math.sqrt(m / hooke.kn(r, m))
    assert t_vc / t_lin == pytest.approx(2.868 * (16 / 15) ** 0.4 / math.pi, rel=1e-3)
    ratio = hertz.contact_time_s(r, m) / hooke.contact_time_s(r, m)
    expected = t_vc / t_lin * (hooke.characteristic_velocity_m_s
                               / HERTZ_TIMESTEP_VELOCITY_M_S) ** 0.2
    assert ratio == pytest.approx(expected, rel=1e-6)


def test_a_softer_wall_pad_gets_the_effective_modulus_asked_for():
    from liggghts_flume.contact import pad_youngs_modulus_pa

    c = ContactModel(wall_pad_modulus_ratio=0.1)
    e_stone, e_pad = c.youngs_by_surface(("flume", "runout", "wall_pad"))[::3]
    nu = c.poisson_ratio
    y_pair = 1.0 / ((1 - nu ** 2) / e_stone + (1 - nu ** 2) / e_pad)
    assert y_pair == pytest.approx(0.1 * c.youngs_effective_pa, rel=1e-12)
    assert c.youngs_by_surface(("flume", "runout"))[1:] == [e_stone, e_stone]
    assert pad_youngs_modulus_pa(5.0, 1.0) == 5.0


@pytest.mark.parametrize("field,value", [("normal_law", "hertzian"), ("rolling_model", "epsd"),
                                         ("wall_pad_modulus_ratio", 0.0),
                                         ("wall_pad_modulus_ratio", 1.5)])
def test_bad_model_choices_name_the_field(field, value):
    with pytest.raises(FlumeInputError, match=field):
        ContactModel(**{field: value})

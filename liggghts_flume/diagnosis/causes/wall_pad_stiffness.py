"""``wall_pad_stiffness``: the wall pad's compliant cover and dielectric, softer than rock.
The paper gives the stones and every surface one effective modulus (Table 6); a capacitive
pad is a polymer layer.  The parameter is the stone-pad effective modulus over the
stone-surface one (atom type 4's Young's modulus, ``ContactModel.wall_pad_modulus_ratio``):
a softer pad lengthens each impact and lowers its raw peak, not its impulse.  Needs runs."""

from ..plausible import PAD_STIFFNESS
from . import ContactCause, register


@register
class WallPadStiffness(ContactCause):
    name = "wall_pad_stiffness"
    meaning = "stone-wall-pad effective modulus relative to the stone-surface one"
    parameter = "modulus ratio (-)"
    # 1: the paper's one material; 0.001: a rubber-like cover (a few MPa against the mapped
    # 8.9 GPa of the pfc_deformability Y*)
    lo, hi = 0.001, 1.0
    log_scale = True
    plausible = PAD_STIFFNESS

    contact_field = "wall_pad_modulus_ratio"
    baseline_property = "wall_pad_modulus_ratio"

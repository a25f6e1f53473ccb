"""Unit conversions: the paper's units (ft, lb, slug, hp, deg) to SI.

Every value read from a vehicle file in paper units carries the unit in its
key (``hull_length_ft``) and is converted exactly once, at load, with these
factors. Inside the code and the MuJoCo model everything is SI.
"""
import math

__all__ = ["FT", "FT2", "FT3", "LBF", "LBM", "SLUG", "SLUG_FT2", "SLUG_FT3", "LBF_FT", "LBF_S_FT", "FT_LBF", "HP", "DEG", "RPM", "G0", "G0_FT_S2", "KNOT", "SUFFIX_TO_SI"]

FT = 0.3048                      #: m per ft (exact)
FT2 = FT * FT                    #: m^2 per ft^2
FT3 = FT * FT * FT               #: m^3 per ft^3
LBF = 4.4482216152605            #: N per lbf (exact)
LBM = 0.45359237                 #: kg per lb of mass (exact)
SLUG = LBF / FT                  #: kg per slug (14.5939...)
SLUG_FT2 = SLUG * FT2            #: kg m^2 per slug ft^2
SLUG_FT3 = SLUG / FT3            #: kg/m^3 per slug/ft^3
LBF_FT = LBF / FT                #: N/m per lbf/ft (spring stiffness)
LBF_S_FT = LBF / FT              #: N s/m per lbf s/ft (damping)
FT_LBF = FT * LBF                #: N m per ft lbf
HP = 550.0 * FT * LBF            #: W per hp (745.699...)
DEG = math.pi / 180.0            #: rad per deg
RPM = 2.0 * math.pi / 60.0       #: rad/s per rev/min
G0 = 9.80665                     #: standard gravity, m/s^2
G0_FT_S2 = G0 / FT               #: standard gravity, ft/s^2 (32.174)
KNOT = 1852.0 / 3600.0           #: m/s per knot

# Converters keyed by the unit suffix used in vehicle files.
SUFFIX_TO_SI = {
    "_ft": FT, "_ft2": FT2, "_ft3": FT3, "_lb": LBF, "_lbm": LBM,
    "_slug": SLUG, "_slug_ft2": SLUG_FT2, "_slug_ft3": SLUG_FT3,
    "_lb_ft": LBF_FT, "_lb_s_ft": LBF_S_FT, "_hp": HP, "_deg": DEG,
    "_rpm": RPM, "_ft_s": FT, "_deg_s": DEG,
    "_m": 1.0, "_m2": 1.0, "_m3": 1.0, "_kg": 1.0, "_n": 1.0, "_rad": 1.0,
    "_per_rad": 1.0, "_s": 1.0,
}

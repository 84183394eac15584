"""Gridded ocean-model currents: CF NetCDF in and out (SPEC 6.2).

:class:`GriddedCurrent` holds a current on a rectilinear grid in the toolkit's
local metres (``x`` east, ``y`` north, ``z`` depth down, ``t`` seconds of mission
time) and interpolates it linearly in t, z, y, x, the values sitting at the
coordinates (CF cell centres). NaN cells are land: their current is 0 in the
interpolation, so the current falls smoothly to 0 towards a coast, and they
form a mask that no path may cross (:meth:`~GriddedCurrent.merge_land`).

Outside the data:

* **x, y** (and **t** when the data has more than one step): :meth:`velocity`
  refuses unless ``extrapolate = "hold"``; :meth:`sample` always holds the edge
  values (planners check a leg's coverage once, with :meth:`check_covers`);
* **depth**: a point shallower than the top level gets the top level (an ocean
  model's top level, within a metre of the surface, stands for the surface layer);
  one deeper than the deepest level is outside the data, as in x, y and t. A
  single level (a surface or depth-averaged product) and a single time step hold
  at every depth and time.

:func:`open_current` reads any CF dataset (HYCOM ``water_u/water_v``, CMEMS
``uo/vo``, merged ``utotal/vtotal``, ``u/v``): it finds the variables and
coordinates by their CF attributes or common names, projects longitudes and
latitudes onto the map's frame with pyproj and cuts the data to the area and
time window needed before loading it (:func:`read_dataset` does the same for a
dataset already open). :func:`to_dataset` writes any toolkit field as a CF-1.8
dataset and :func:`synthetic_pair` makes a forecast/truth pair.

This module is the public face of three private ones: the field
(``_gridfield``), the reader (``_cfread``) and the writer (``_cfwrite``).
"""

from armpa_opt.world._cfread import (
    COORDINATE_KEYS,
    FRAME_ATTRIBUTES,
    START_ATTRIBUTE,
    open_current,
    parse_current_spec,
    read_dataset,
)
from armpa_opt.world._cfwrite import export_netcdf, synthetic_pair, to_dataset
from armpa_opt.world._gridfield import EXTRAPOLATE, GriddedCurrent

__all__ = [
    "COORDINATE_KEYS",
    "EXTRAPOLATE",
    "FRAME_ATTRIBUTES",
    "START_ATTRIBUTE",
    "GriddedCurrent",
    "export_netcdf",
    "open_current",
    "parse_current_spec",
    "read_dataset",
    "synthetic_pair",
    "to_dataset",
]

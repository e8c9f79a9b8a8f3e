"""Error checks of fem2d fields."""

import numpy as np

from screening.scene.estimate import radial_field_function
from screening.scene.scene import Scene


def test_radial_field_function_directions():
    f = Scene(5.0, 50.0, 1.0).closed_form()
    x = np.array([[5.0, 0.0, 30.0], [0.0, 5.0, 40.0]])
    radial = radial_field_function(f, "radial")(x)
    rotation = radial_field_function(f, "rotation")(x)
    r = np.hypot(*x)
    assert np.allclose(np.hypot(*radial), f.displacement(r), rtol=1e-14)
    assert np.allclose(np.sum(radial * x, axis=0), r * f.displacement(r), rtol=1e-14)
    assert np.allclose(np.sum(rotation * x, axis=0), 0.0, atol=1e-14)
    assert np.allclose(radial[:, 0], [1.0, 0.0])

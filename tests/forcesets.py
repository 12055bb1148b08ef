"""Force sets shared by the engine tests (imported by the test modules; not a test file)."""


from handgrasp import human as human_data
from handgrasp.forceset import ForceSet


def human_bases():
    """(index (4, 7), thumb (3, 10)) cadaveric basis vectors at maximal tension (handgrasp.human)."""
    return human_data.index_basis(), human_data.thumb_basis()


def random_forceset(rng, m, k, scale=10.0, min_miv=1e-3):
    """Random Gaussian FFS (m tendons, k slice rows) with the origin interior (rejection sampling)."""
    while True:
        A = rng.normal(size=(3, m)) * scale
        C = rng.normal(size=(k, m)) if k else None
        fs = ForceSet.from_basis(A, C)
        if fs.miv > min_miv:
            return fs

"""PySPH's rings example, run with its force evaluations counted (PySPH's interpreter).

Run by ``pysph_rings.py`` with the interpreter of ``benchmarks/.venv-pysph`` (it imports
PySPH, never sphstudy): ``python pysph_counted.py EXAMPLE INTEGRATOR [PySPH options]``,
``INTEGRATOR`` one of ``default`` (the example's scheme as it is: ElasticSolidsScheme's
EPECIntegrator), ``epec`` or ``pec``. The last line printed is JSON:

- ``integrator``: the class of the integrator the solver ran;
- ``evaluations``: calls of ``Integrator.compute_accelerations`` during the run, counted
  by wrapping that method (PySPH's compiled ``one_timestep`` calls it through the Python
  integrator object, so every evaluation passes the wrapper);
- ``per_step_in_source``: the ``compute_accelerations`` calls written in that class's
  ``one_timestep`` (the code PySPH compiles into its step);
- ``groups``: the neighbour loops of one evaluation (the scheme's equation groups with
  an equation that has sources);
- ``steps``: the solver's iteration count; ``particles``;
- ``kinetic_ratio``: the final kinetic energy over the initial one, and ``finite``:
  whether every velocity is finite. An elastic collision cannot gain energy, so a ratio
  above 1 (beyond round-off) is an instability.
"""

import importlib.util
import inspect
import json
import re
import sys

import numpy as np
from pysph.sph.integrator import EPECIntegrator, Integrator, PECIntegrator

CHOICES = {"default": None, "epec": EPECIntegrator, "pec": PECIntegrator}


def main():
    example, choice, argv = sys.argv[1], sys.argv[2], sys.argv[3:]
    spec = importlib.util.spec_from_file_location("rings_example", example)
    rings = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rings)
    counted = {"evaluations": 0}
    evaluate = Integrator.compute_accelerations

    def compute_accelerations(self, *args, **kwargs):
        counted["evaluations"] += 1
        return evaluate(self, *args, **kwargs)

    Integrator.compute_accelerations = compute_accelerations

    class Rings(rings.Rings):
        def create_particles(self):
            particles = super().create_particles()
            self.kinetic0 = _kinetic(particles)
            return particles

        def create_scheme(self):
            scheme = super().create_scheme()
            if CHOICES[choice] is not None:
                scheme.configure_solver(dt=self.dt, tf=self.tf, pfreq=500,
                                        integrator_cls=CHOICES[choice])
            return scheme

    app = Rings()
    app.run(argv)
    integrator = type(app.solver.integrator)
    source = inspect.getsource(integrator.one_timestep)
    pa = app.particles[0]
    print(json.dumps({
        "integrator": integrator.__name__,
        "evaluations": counted["evaluations"],
        "per_step_in_source": len(re.findall(r"self\.compute_accelerations\(", source)),
        "groups": sum(any(eq.sources for eq in group.equations)
                      for group in app.scheme.get_equations()),
        "steps": int(app.solver.count), "particles": int(pa.get_number_of_particles()),
        "kinetic_ratio": _kinetic(app.particles) / app.kinetic0,
        "finite": bool(np.isfinite(pa.u).all() and np.isfinite(pa.v).all())}))


def _kinetic(particles):
    return sum(0.5 * float(np.sum(pa.m * (pa.u ** 2 + pa.v ** 2))) for pa in particles)


if __name__ == "__main__":
    main()

"""
Hello world: one co-designed grasp
==================================

A two-link finger (``whole_arm_2r``) wraps around a rubber-like ellipse; IPOPT
chooses the finger's dimensions, its joint angles and its four PD gains so that
the grasp is in equilibrium, inside the friction cones, and certified stable by
the asymmetric criterion (:doc:`/theory/stability`). This is one (combination,
cell) solve of Algorithm 6.1; ``codesign run`` does thousands of them
(:doc:`/guide/first_study`). Every number is explained in its comment.
"""

import gripper_topologies
from codesign.contact import rubber_like
from codesign.maps import gain_units
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import Combination, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse

law = rubber_like()  # Hertz-Walton contact, G = 0.5 MPa, nu = 0.47, friction mu = 0.8
topology = gripper_topologies.load("whole_arm_2r")  # 2R finger, one 30 mm pad per link
model = GraspModel(topology, law, "scalar")  # PD gains kps, kpas, kds, kdas
shape = Ellipse(0.12, 0.08)  # semi-axes [m]: the whole-arm paper's ellipse
mass = shape.mass_properties(density=950.0, thickness=0.06)  # rubber [kg/m^3], 60 mm thick
boundary = shape.sample(36)  # 36 points, 1/36 of the perimeter apart, anticlockwise from +x
# pad 1 touches sample 27 (s = 27/36 = 0.75, under the object), pad 2 sample 4 (upper right)
contacts = ContactGeometry.from_boundary(boundary, [27, 4], mass.centroid)
# object centre at (20, 170) mm, unrotated; starting guesses: penetrations 1 mm, Walton
# slopes c = 0; the boundary points keep the links off the object; gravity along -y
grasp = Combination(contacts, [0.02, 0.17, 0.0], mass.mass, mass.inertia, boundary.points,
                    boundary.normals, dn=[1e-3, 1e-3], slopes=[0, 0],
                    gravity=[0, -9.81])  # fmt: skip
# contact forces in [1, 50] N; gain bounds [N*m/rad] x2, [N*m*s/rad] x2; use 80 % of the
# friction cone; links keep 10 mm from the object
problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=[0, -1e4, 0, -100],
                       gain_upper=[1e4, 1e4, 100, 100], friction_margin=0.8, clearance=0.01,
                       outline_samples=36)  # fmt: skip
design = build_nlp(problem, NLPOptions(stability="criterion")).solve(grasp)
print(f"{design.status}: verified {design.success}")
for name, value in zip(topology.dimension_names, design.dims, strict=True):
    print(f"  {name} = {value:.4f} m")
for name, value, unit in zip(model.controller.gain_names, design.gains, gain_units(model),
                             strict=True):  # fmt: skip
    print(f"  {name} = {value:.4g} {unit}")
print(f"  criterion margin {design.margin:.3f}, decay rate {design.decay_rate:.1f} 1/s")

# %%
# The grasp to scale: the finger, its pads, the contact forces and the object.
from codesign.plots import plot_grasp

fig = plot_grasp(model, design.point, shape)

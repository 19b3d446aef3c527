"""
The asymmetric contact stiffness
================================

A Hertz–Walton contact loaded along the slope :math:`c = \\delta_t/\\delta_n`
has the stiffness matrix of :doc:`/theory/contact`: its upper-right entry (the
tangential force's dependence on the normal penetration) has no partner below.
This example checks the package's closed form against central finite differences
of the force law itself, then compares the two bounds on the slope: where the
symmetric part stays positive definite, and where the contact sticks.
"""

import matplotlib.pyplot as plt
import numpy as np

from codesign.contact import HertzWalton

law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8)  # rubber-like [Pa], [-], [-]
R, dn, c = 0.02, 1e-3, 0.5  # effective radius [m], penetration [m], loading slope [-]
K = np.asarray(law.stiffness(R, dn, c), dtype=float)  # rows (f_t, f_n), columns (dt, dn)

h = 1e-7  # finite-difference step [m]


def forces(dt, dn):
    """Elastic (f_t, f_n) [N] at the displacements (dt, dn) [m]."""
    return np.array([law.tangential_force(R, dn, dt), law.normal_force(R, dn)], dtype=float)


dt = c * dn  # the point on the linear loading path
fd = np.column_stack([(forces(dt + h, dn) - forces(dt - h, dn)) / (2 * h),
                      (forces(dt, dn + h) - forces(dt, dn - h)) / (2 * h)])  # fmt: skip
print("closed form [N/m]:\n", K.round(1))
print("finite differences [N/m]:\n", fd.round(1))
print(f"largest relative difference {np.abs(K - fd).max() / np.abs(K).max():.1e}")
print("skew part (K - K^T)/2 [N/m]:\n", ((K - K.T) / 2).round(1))

# %%
# Two bounds on the loading slope
# -------------------------------
# The symmetric part :math:`(K_i)_s` is positive definite for
# :math:`|c| < 2\sqrt{3(2-\nu)/(1-\nu)}`; the contact sticks for
# :math:`|c| \le \mu(2-\nu)/(2(1-\nu))`. Over every Poisson ratio of common
# materials the friction bound is the tighter by a factor of at least four.
nu = np.linspace(0.0, 0.5, 101)
pd_bound = [HertzWalton(G=1e6, nu=v, mu=1.0).pd_slope_bound() for v in nu]
fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
ax.plot(nu, pd_bound, label=r"$(K_i)_s \succ 0$: $2\sqrt{3(2-\nu)/(1-\nu)}$")
for mu in (1.0, 0.5):
    stick = [HertzWalton(G=1e6, nu=v, mu=mu).slope_bound() for v in nu]
    ax.plot(nu, stick, label=rf"sticks, $\mu$ = {mu:g}: $\mu(2-\nu)/(2(1-\nu))$")
ax.set_xlabel("Poisson ratio ν [-]")
ax.set_ylabel("largest loading slope |c| [-]")
ax.set_ylim(0, 6.5)
ax.legend(fontsize="small")
ax.set_title("every loading that sticks has a positive definite symmetric stiffness")

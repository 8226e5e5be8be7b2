"""Grain-grain penalty contact for the explicit solver (stage 3b): the contract.

The solver builds one :class:`GrainContact` from the mesh and calls :meth:`GrainContact.add_forces`
once per step; it adds the contact forces (N) into the solver's force array and leaves the
penalty energy (J), the friction dissipation (J) and the contact statistics on the object.
:mod:`.reference` implements the same rules in plain NumPy; the tests compare the two.

* **Node to surface, symmetric.** Every surface node of body A is tested against the surface
  triangles of every other body B, and the nodes of B against A's triangles: two passes, each its
  own spring. A body never contacts itself; pieces of one sphere cut by the box are different
  bodies and do contact each other.
* **Which face.** For a node p and a body B, the nearest triangle of B within ``reach``
  (``contact.penetration_limit`` h, h the median surface edge; closest point q by Ericson's
  region method) decides. p is in contact when it lies behind B's surface at q:
  (p - q) . n_psi < 0 with n_psi the angle-weighted pseudo-normal at q (Baerentzen & Aanaes
  2005): the face normal inside a face, the sum of the unit normals of the faces that share q's
  edge, or their angle-weighted sum at a vertex (faces at equal distance within a relative
  1e-9). One face's plane alone is wrong at convex edges (a node just outside a grain's rim
  lies behind the sphere facet's plane). The force goes to the tied face p lies most squarely
  behind, the largest (q - p) . n/|n|, then the lower triangle index.
* **Force.** With g = |q - p| (m) the force on p is k (q - p): along the face normal when q is
  inside the face, along q - p on an edge or vertex. The face's nodes get -w_i k (q - p) with
  the barycentric weights w of q, so forces sum to zero and moments balance. Energy 1/2 k g^2
  (a closing rough layer's: below), with -dE/dp equal to the force.
* **Stiffness.** LS-DYNA's rule for a segment of a solid element, k = SLSFAC K A^2 / V (N/m),
  SLSFAC = ``contact.penalty_scale`` (4.0 by default, presets/defaults/contact.yaml), K the bulk
  modulus (Pa), A the face area, V the volume of the tet owning the face; carried by the nodes:
  a node's k is the mean over its own surface faces and stays the same whichever face of the
  other body it meets, so the energy is continuous. Capped so that each spring keeps
  omega dt_solid <= beta / sqrt(2) (beta = ``contact.max_omega_dt``), omega^2 = k (1/m_p + 1/m_B)
  with m_B the lightest surface node of the other body: a node is a slave once and a face node
  of about one slave's worth of weight, so the assembled contact has omega dt_solid <= beta
  (Gershgorin). With the element's stiffest mode at omega_e = 2/dt_solid (dt_solid = min l/c,
  the solid's proven stable step) the squares add, and dt = s dt_solid is stable for
  s <= :func:`time_step_factor` (beta) = 1/sqrt(1 + beta^2/4): 0.819 for beta = 1.4 (the
  config refuses a larger ``fem.time_step_safety``).
* **Rough grains** (optional, ``contact.interface_stiffness`` = k_n, Pa/m): a grain's asperity
  layer as a spring of k_n per unit area of contact, in series with each node's penalty:
  k_r = k_n A_node / 2 (A_node the tributary area; half because both sides' nodes press, each
  through its own spring). Unlike the penalty's own gap it is a property of the surface, the
  same at every h. Linear (k = k_pen k_r / (k_pen + k_r)), or with ``contact.interface_closure``
  = u_max (m) hyperbolic, t = k_n u / (1 - u/u_max) (Goodman 1976; Bandis, Lumsden & Barton
  1983): it stiffens with the traction and closes by at most u_max, so that beyond pore
  closure the grains meet as solids. The force law, its energy and tangent: :mod:`.law`. The
  force is then F(g) along q - p (k above is its secant F/g), the Coulomb cap mu F, the stick
  spring's k_t = ``friction_stiffness`` dF/dg, and the cap below bounds the penalty, which the
  tangent never exceeds (for a linear layer the series value). The edge pass uses the same law.
* **Edge to edge** (optional, ``contact.edge_to_edge``): two faceted surfaces can interleave
  with every node of each outside the other (a ridge of one passing under a ridge of the
  other between their nodes), which node-to-surface cannot see. The edge pass finds surface
  edges of different bodies crossed that way and pushes them apart with a spring between
  their closest points, as stiff as the nodes' (:mod:`.edges`). Frictionless.
* **Friction** (optional, ``contact.friction`` = mu), applied at the node and at the face
  point, g apart (a couple g F_t, g << h, as in every node-to-segment scheme); the energy it
  dissipates is integrated into :attr:`GrainContact.friction_work`.
  - The spring law (``contact.friction_law: spring``, the default): Coulomb's law with an
    elastic stick. Each record keeps a stick force s on its node while it stays in contact.
    Each step s is turned into the plane normal to q - p (its length kept), loaded by
    -k_t v_t dt (k_t = ``contact.friction_stiffness`` k, v_t dt the relative tangential move
    of p and the face point over the last step) and, where longer than mu k g, scaled back to
    it (a slip, dissipating mu k g (|trial| - mu k g) / k_t). It holds a pull below mu F_n
    at rest. The stick forces are the contact's history: a build carries them to its new
    records by (node, other body), a checkpoint keeps them. With k_t <= k a spring's
    stiffness stays k in every direction, so the stable step is the frictionless one. The
    move is the solver's v dt (x_n - x_(n-1) in its central differences); a kinetic-damping
    reset (fem/relaxation.py), which zeroes v after a step, drops that one step's move.
  - The velocity law (``friction_law: velocity``): regularised Coulomb,
    F_t = -mu k g v_t / sqrt(|v_t|^2 + v_eps^2), v_t the tangential velocity (m/s) of p
    relative to the face point. It has no force at rest, so a state under a tangential load
    creeps at ~v_eps.
* **Statistics.** Contacting nodes: distinct surface nodes in contact with at least one body.
  Body pairs: distinct unordered (A, B) with a contact in either pass. Contact area (m^2): the
  sum over contacting nodes of their tributary area (a third of each adjacent surface triangle),
  halved because both sides of an interface carry contacting nodes.

broad_phase finds the candidate pairs, narrow_phase evaluates the records each step, edges
the edge pass, setup holds the once-per-mesh NumPy set-up; the results do not depend on either
phase's shortcuts.
"""

from .grain_contact import ContactStats, GrainContact
from .setup import face_stiffness, surface_element_size, time_step_factor

__all__ = ["ContactStats", "GrainContact", "face_stiffness", "surface_element_size",
           "time_step_factor"]

*KEYWORD
$ porous-eos 0.1.0 lsdyna export: LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)
$ source: sjobo.h5 (created 2026-12-24T07:04:50+00:00)
$ units kg-mm-ms: mass kg, length mm, time ms; density kg/mm^3, pressure GPa, speed mm/ms
$ realization spread (1 sigma, 9 realizations): compaction pressure 0.000259 to 0.0346 GPa at the knots (at most 2.17 % of P); sound speed 4.82e-13 to 109 mm/ms at the knots (at most 9.22 % of c)
$ discretization error (grid convergence index; 2 mesh sizes, finest h = 0.0504 mm, loading assumed order 1): compaction pressure 0.000591 to 1.13 GPa at the knots (at most 181 % of P); sound speed 0 to 1.12e+03 mm/ms at the knots (at most 115 % of c)
$ pressure and bulk modulus in GPa, density in kg/mm^3, EV = ln(V/V0) = ln(rho0/rho), rho0 = 1.689029E-06 kg/mm^3
$
$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.
*EOS_TABULATED_COMPACTION
$#   eosid      gama        e0        v0       lcc       lct       lck      lcid
         1 0.000E+00 0.000E+00 1.000E+00         0         0         0         0
$#           ev1             ev2             ev3             ev4             ev5
  0.00000000E+00 -1.97455548E-01 -2.92805773E-01 -3.48250516E-01 -3.87288217E-01
$#           ev6             ev7             ev8             ev9            ev10
 -4.17696602E-01 -4.40203934E-01 -4.62215817E-01 -4.98227157E-01 -5.45716131E-01
$#            c1              c2              c3              c4              c5
  2.27685291E-04  3.94004134E-02  9.73395784E-02  1.71949933E-01  2.72567150E-01
$#            c6              c7              c8              c9             c10
  4.19511054E-01  6.22513680E-01  9.75127529E-01  1.95416572E+00  3.76697827E+00
$#            t1              t2              t3              t4              t5
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            t6              t7              t8              t9             t10
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            k1              k2              k3              k4              k5
  6.54991278E-01  8.22499121E+00  1.61266119E+01  2.17256460E+01  2.60555063E+01
$#            k6              k7              k8              k9             k10
  2.94869102E+01  3.22838346E+01  3.37549957E+01  3.55169321E+01  4.14700000E+01
$
$ Soil and foam (MAT 5) with the same compaction curve. G (Poisson's ratio 0.3 on KUN) and
$ A0..A2 (cohesionless cone, friction angle 30 deg) are assumptions, not computed:
$ replace them with measured shear properties. KUN = the largest K of the EOS table.
*MAT_SOIL_AND_FOAM
$#     mid        ro         g       kun        a0        a1        a2        pc
         1 1.689E-06 1.914E+01 4.147E+01 0.000E+00 0.000E+00 4.800E-01 0.000E+00
$#     vcr       ref
 0.000E+00 0.000E+00
$#    eps1      eps2      eps3      eps4      eps5      eps6      eps7      eps8
 0.000E+00-1.975E-01-2.928E-01-3.483E-01-3.873E-01-4.177E-01-4.402E-01-4.622E-01
$#    eps9     eps10
-4.982E-01-5.457E-01
$#      p1        p2        p3        p4        p5        p6        p7        p8
 2.277E-04 3.940E-02 9.734E-02 1.719E-01 2.726E-01 4.195E-01 6.225E-01 9.751E-01
$#      p9       p10
 1.954E+00 3.767E+00
*END

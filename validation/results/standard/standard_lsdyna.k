*KEYWORD
$ porous-eos 0.1.0 lsdyna export: LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)
$ source: standard.h5 (created 2026-12-18T16:05:07+00:00)
$ units kg-mm-ms: mass kg, length mm, time ms; density kg/mm^3, pressure GPa, speed mm/ms
$ discretization error (grid convergence index; 2 mesh sizes, finest h = 0.0841 mm, loading assumed order 1): compaction pressure 0.00102 to 2.5 GPa at the knots (at most 131 % of P); sound speed 0 to 1.3e+03 mm/ms at the knots (at most 70.7 % of c)
$ pressure and bulk modulus in GPa, density in kg/mm^3, EV = ln(V/V0) = ln(rho0/rho), rho0 = 1.689029E-06 kg/mm^3
$
$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.
*EOS_TABULATED_COMPACTION
$#   eosid      gama        e0        v0       lcc       lct       lck      lcid
         1 0.000E+00 0.000E+00 1.000E+00         0         0         0         0
$#           ev1             ev2             ev3             ev4             ev5
  0.00000000E+00 -1.95961237E-01 -2.79138850E-01 -3.30108371E-01 -3.68589209E-01
$#           ev6             ev7             ev8             ev9            ev10
 -4.03215925E-01 -4.30788832E-01 -4.56470028E-01 -5.10312494E-01 -5.45716131E-01
$#            c1              c2              c3              c4              c5
  2.94445001E-04  4.43651292E-02  9.32484119E-02  1.54658705E-01  2.35175952E-01
$#            c6              c7              c8              c9             c10
  3.65761878E-01  5.51402072E-01  8.42318842E-01  1.80942361E+00  3.20692055E+00
$#            t1              t2              t3              t4              t5
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            t6              t7              t8              t9             t10
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            k1              k2              k3              k4              k5
  2.41007524E+00  6.82827842E+00  1.12816494E+01  1.52763621E+01  1.87708595E+01
$#            k6              k7              k8              k9             k10
  2.21625391E+01  2.48965203E+01  2.73145317E+01  3.07073110E+01  4.14700000E+01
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
 0.000E+00-1.960E-01-2.791E-01-3.301E-01-3.686E-01-4.032E-01-4.308E-01-4.565E-01
$#    eps9     eps10
-5.103E-01-5.457E-01
$#      p1        p2        p3        p4        p5        p6        p7        p8
 2.944E-04 4.437E-02 9.325E-02 1.547E-01 2.352E-01 3.658E-01 5.514E-01 8.423E-01
$#      p9       p10
 1.809E+00 3.207E+00
*END

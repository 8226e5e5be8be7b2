*KEYWORD
$ porous-eos 0.1.0 lsdyna export: LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)
$ source: standard.h5 (created 2026-12-14T06:52:46+00:00)
$ units kg-mm-ms: mass kg, length mm, time ms; density kg/mm^3, pressure GPa, speed mm/ms
$ pressure and bulk modulus in GPa, density in kg/mm^3, EV = ln(V/V0) = ln(rho0/rho), rho0 = 1.645672E-06 kg/mm^3
$
$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.
*EOS_TABULATED_COMPACTION
$#   eosid      gama        e0        v0       lcc       lct       lck      lcid
         1 0.000E+00 0.000E+00 1.000E+00         0         0         0         0
$#           ev1             ev2             ev3             ev4             ev5
  0.00000000E+00 -1.70231229E-01 -2.88503299E-01 -3.48931906E-01 -3.89028149E-01
$#           ev6             ev7             ev8             ev9            ev10
 -4.23789629E-01 -4.52477054E-01 -4.80364408E-01 -5.36173378E-01 -5.71720827E-01
$#            c1              c2              c3              c4              c5
  5.99238966E-03  2.72691094E-02  8.21660085E-02  1.48247290E-01  2.27342156E-01
$#            c6              c7              c8              c9             c10
  3.46102494E-01  5.26343951E-01  8.28296589E-01  1.81160273E+00  3.21111043E+00
$#            t1              t2              t3              t4              t5
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            t6              t7              t8              t9             t10
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            k1              k2              k3              k4              k5
  1.98640855E+00  2.35504418E+00  1.03466510E+01  1.48210563E+01  1.81787412E+01
$#            k6              k7              k8              k9             k10
  2.15619030E+01  2.44462616E+01  2.71611971E+01  3.06728897E+01  4.14700000E+01
$
$ Soil and foam (MAT 5) with the same compaction curve. G (Poisson's ratio 0.3 on KUN) and
$ A0..A2 (cohesionless cone, friction angle 30 deg) are assumptions, not computed:
$ replace them with measured shear properties. KUN = the largest K of the EOS table.
*MAT_SOIL_AND_FOAM
$#     mid        ro         g       kun        a0        a1        a2        pc
         1 1.646E-06 1.914E+01 4.147E+01 0.000E+00 0.000E+00 4.800E-01 0.000E+00
$#     vcr       ref
 0.000E+00 0.000E+00
$#    eps1      eps2      eps3      eps4      eps5      eps6      eps7      eps8
 0.000E+00-1.702E-01-2.885E-01-3.489E-01-3.890E-01-4.238E-01-4.525E-01-4.804E-01
$#    eps9     eps10
-5.362E-01-5.717E-01
$#      p1        p2        p3        p4        p5        p6        p7        p8
 5.992E-03 2.727E-02 8.217E-02 1.482E-01 2.273E-01 3.461E-01 5.263E-01 8.283E-01
$#      p9       p10
 1.812E+00 3.211E+00
*END

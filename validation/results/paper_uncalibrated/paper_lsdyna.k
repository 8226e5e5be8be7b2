*KEYWORD
$ porous-eos 0.1.0 lsdyna export: LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)
$ source: paper.h5 (created 2026-12-14T12:23:56+00:00)
$ units kg-mm-ms: mass kg, length mm, time ms; density kg/mm^3, pressure GPa, speed mm/ms
$ pressure and bulk modulus in GPa, density in kg/mm^3, EV = ln(V/V0) = ln(rho0/rho), rho0 = 1.672409E-06 kg/mm^3
$
$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.
*EOS_TABULATED_COMPACTION
$#   eosid      gama        e0        v0       lcc       lct       lck      lcid
         1 0.000E+00 0.000E+00 1.000E+00         0         0         0         0
$#           ev1             ev2             ev3             ev4             ev5
  0.00000000E+00 -1.80141789E-01 -3.00165946E-01 -3.62977517E-01 -3.99853175E-01
$#           ev6             ev7             ev8             ev9            ev10
 -4.29375041E-01 -4.53327830E-01 -4.74405504E-01 -5.15273116E-01 -5.55604865E-01
$#            c1              c2              c3              c4              c5
  7.49381311E-03  2.87080492E-02  8.28986909E-02  1.54680449E-01  2.34639727E-01
$#            c6              c7              c8              c9             c10
  3.55689356E-01  5.49866737E-01  8.72114527E-01  1.91615554E+00  3.47478121E+00
$#            t1              t2              t3              t4              t5
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            t6              t7              t8              t9             t10
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            k1              k2              k3              k4              k5
  2.11509678E+00  3.13303029E+00  1.30019530E+01  1.83664440E+01  2.23829437E+01
$#            k6              k7              k8              k9             k10
  2.60533189E+01  2.87585254E+01  3.13448819E+01  3.36149505E+01  4.14700000E+01
$
$ Soil and foam (MAT 5) with the same compaction curve. G (Poisson's ratio 0.3 on KUN) and
$ A0..A2 (cohesionless cone, friction angle 30 deg) are assumptions, not computed:
$ replace them with measured shear properties. KUN = the largest K of the EOS table.
*MAT_SOIL_AND_FOAM
$#     mid        ro         g       kun        a0        a1        a2        pc
         1 1.672E-06 1.914E+01 4.147E+01 0.000E+00 0.000E+00 4.800E-01 0.000E+00
$#     vcr       ref
 0.000E+00 0.000E+00
$#    eps1      eps2      eps3      eps4      eps5      eps6      eps7      eps8
 0.000E+00-1.801E-01-3.002E-01-3.630E-01-3.999E-01-4.294E-01-4.533E-01-4.744E-01
$#    eps9     eps10
-5.153E-01-5.556E-01
$#      p1        p2        p3        p4        p5        p6        p7        p8
 7.494E-03 2.871E-02 8.290E-02 1.547E-01 2.346E-01 3.557E-01 5.499E-01 8.721E-01
$#      p9       p10
 1.916E+00 3.475E+00
*END

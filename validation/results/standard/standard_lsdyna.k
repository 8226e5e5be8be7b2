*KEYWORD
$ porous-eos 0.1.0 lsdyna export: LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)
$ source: standard.h5 (created 2026-12-23T16:32:29+00:00)
$ units kg-mm-ms: mass kg, length mm, time ms; density kg/mm^3, pressure GPa, speed mm/ms
$ realization spread (1 sigma, 9 realizations): compaction pressure 0.000462 to 0.0315 GPa at the knots (at most 2.37 % of P); sound speed 4.82e-13 to 78.1 mm/ms at the knots (at most 6.63 % of c)
$ discretization error (grid convergence index; 2 mesh sizes, finest h = 0.0841 mm, loading assumed order 1): compaction pressure 0.000857 to 2.69 GPa at the knots (at most 125 % of P); sound speed 0 to 951 mm/ms at the knots (at most 54.3 % of c)
$ pressure and bulk modulus in GPa, density in kg/mm^3, EV = ln(V/V0) = ln(rho0/rho), rho0 = 1.689029E-06 kg/mm^3
$
$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.
*EOS_TABULATED_COMPACTION
$#   eosid      gama        e0        v0       lcc       lct       lck      lcid
         1 0.000E+00 0.000E+00 1.000E+00         0         0         0         0
$#           ev1             ev2             ev3             ev4             ev5
  0.00000000E+00 -1.98947629E-01 -2.81887218E-01 -3.32720344E-01 -3.72357088E-01
$#           ev6             ev7             ev8             ev9            ev10
 -4.04430689E-01 -4.29605687E-01 -4.55316898E-01 -5.09219843E-01 -5.45716131E-01
$#            c1              c2              c3              c4              c5
  2.57089445E-04  4.62084712E-02  9.75900121E-02  1.63441977E-01  2.54388058E-01
$#            c6              c7              c8              c9             c10
  3.91110967E-01  5.83122546E-01  9.09441629E-01  2.00518129E+00  3.43057272E+00
$#            t1              t2              t3              t4              t5
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            t6              t7              t8              t9             t10
  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00  0.00000000E+00
$#            k1              k2              k3              k4              k5
  2.34075253E+00  8.83458897E+00  1.50353022E+01  1.98555635E+01  2.40350563E+01
$#            k6              k7              k8              k9             k10
  2.74837876E+01  3.00134981E+01  3.21891237E+01  3.51175955E+01  4.14700000E+01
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
 0.000E+00-1.989E-01-2.819E-01-3.327E-01-3.724E-01-4.044E-01-4.296E-01-4.553E-01
$#    eps9     eps10
-5.092E-01-5.457E-01
$#      p1        p2        p3        p4        p5        p6        p7        p8
 2.571E-04 4.621E-02 9.759E-02 1.634E-01 2.544E-01 3.911E-01 5.831E-01 9.094E-01
$#      p9       p10
 2.005E+00 3.431E+00
*END

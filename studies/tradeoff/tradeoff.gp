# Tradeoff figures from the study CSVs (scripts/results/tradeoff.sh). Call:
#   gnuplot -e "dir='results/tradeoff'" studies/tradeoff/tradeoff.gp
if (!exists("dir")) dir = "results/tradeoff"
set datafile separator ","
set terminal pngcairo size 1200,900 font "Sans,10" noenhanced
set grid
set key top left
ok(c) = strcol("status") eq "ok" ? column(c) : NaN
sel(c, g1, g2) = (strcol("status") eq "ok" && abs(column("gamma1") - g1) < 1e-9 && abs(column("gamma2") - g2) < 1e-6) ? column(c) : NaN
f = dir."/psi_vs_alpha.csv"

# 1. Psi1, Psi2, Psi3, r against alpha (gamma2 = 200), one curve per gamma1.
set output dir."/psi_vs_alpha.png"
set multiplot layout 2,2 title "Bounds (35)-(37) and (39) against alpha in (1, 1/gamma1); VI.A design, gamma2 = 200, tau = 0.01 s, Omega1 = 0.5"
set logscale y
set xlabel "alpha"
do for [q in "psi1 psi2 psi3 r"] {
  set ylabel q
  plot for [g in "0.3 0.5 0.7"] f using (sel("alpha", g+0, 200)):(sel(q, g+0, 200)) with lines lw 2 title "gamma1 = ".g
}
unset multiplot
unset logscale y

# 2. Ultimate bound against convergence rate as alpha runs (Remark 8), three c_r variants; the
#    printed variant's optimum alpha* (docs/theory.md section 4) marked with a cross (VI.A: delta* = 1.5,
#    lambda_min(Q) = 2, lambda_max(P) = 0.5).
lq = 2.0; dlt = 1.5; lp = 0.5
astar(g1, g2) = (bb = 1 + g2*lq, (g1 + sqrt(g1*(bb-1)*(bb-g1)))/(bb*g1))
psi1_at(g1, g2, a) = sqrt(dlt**2/(g1*g2*(1/g1 - a))/lq)
eta_at(g2, a) = (a - 1)/(g2*a)/lq
crp_at(g1, g2, a) = eta_at(g2, a)/(2*(1 + eta_at(g2, a))*(lp > 1/(g2*a) ? lp : 1/(g2*a))*psi1_at(g1, g2, a)**2)
set output dir."/bound_vs_rate.png"
set multiplot layout 3,3 title "Psi1 against the Corollary 2 rate as alpha runs over (1, 1/gamma1); rows: gamma2 = 50, 200, 1000; x: alpha* of the printed rate"
set logscale xy
do for [g2 in "50 200 1000"] {
  do for [v in "cr_printed cr_ecr1 cr_ecr2"] {
    set xlabel v." (1/s)"
    set ylabel "Psi1 (gamma2 = ".g2.")"
    if (v eq "cr_ecr2") { unset logscale x } else { set logscale x }
    unset label
    if (v eq "cr_printed") {
      do for [g in "0.3 0.5 0.7"] {
        as = astar(g+0, g2+0)
        set label "" at crp_at(g+0, g2+0, as), psi1_at(g+0, g2+0, as) point pt 2 ps 2.5 lw 2 lc "black"
      }
    }
    plot for [g in "0.3 0.5 0.7"] f using (sel(v, g+0, g2+0)):(sel("psi1", g+0, g2+0)) with lines lw 2 title "gamma1 = ".g
  }
}
unset multiplot
unset label
unset logscale xy

# 3. Bounds against gamma2 (alpha = 1/sqrt(gamma1)) and the tightest r over (gamma1, alpha).
g = dir."/bounds_vs_gamma2.csv"
t = dir."/tightest_vs_gamma2.csv"
set output dir."/bounds_vs_gamma2.png"
set multiplot layout 1,2 title "Bounds against gamma2; VI.A design"
set logscale xy
set xlabel "gamma2"
set ylabel "bound"
set key bottom left
plot for [q in "psi1 psi2 psi3 r"] g using (abs(column("gamma1")-0.5)<1e-9 ? ok("gamma2") : NaN):(ok(q)) with lines lw 2 title q." (gamma1 = 0.5, alpha = sqrt 2)", \
     g using (abs(column("gamma1")-0.5)<1e-9 ? ok("gamma2") : NaN):(ok("rigorous_e_bound")) with lines lw 2 dt 2 title "rigorous bound on e (theory.md section 3)", \
     g using (abs(column("gamma1")-0.5)<1e-9 ? ok("gamma2") : NaN):(ok("psi1_inf")) with lines lw 1 dt 3 title "inf Psi1"
set ylabel "tightest r (NLopt over gamma1, alpha)"
plot for [tau in "0.001 0.01 0.1"] t using (abs(column("tau_s")-(tau+0))<1e-12 ? ok("gamma2") : NaN):(ok("r")) with lines lw 2 title "tau = ".tau." s"
unset multiplot

# 4. Bounds against mu.
m = dir."/bounds_vs_mu.csv"
set output dir."/bounds_vs_mu.png"
set multiplot layout 2,2 title "Bounds against mu = 1/gamma1 - alpha; VI.A design, gamma2 = 200"
set logscale y
unset logscale x
set xlabel "mu"
set key top right
do for [q in "psi1 psi2 psi3 r"] {
  set ylabel q
  plot for [gg in "0.3 0.5 0.7"] m using (abs(column("gamma1")-(gg+0))<1e-9 ? ok("mu") : NaN):(ok(q)) with lines lw 2 title "gamma1 = ".gg
}
unset multiplot

# 5. Simulation against the bounds across gamma2 and tau.
s = dir."/sim_vs_bounds.csv"
max3(a, b, c) = (a > b ? (a > c ? a : c) : (b > c ? b : c))
set output dir."/sim_vs_bounds.png"
set multiplot layout 2,2 title "Worst simulated tail max|e| (t >= 10 s) over admissible weights against the bounds; VI.A, h = 0.125 ms (converged at h/2)"
set logscale xy
set xlabel "gamma2"
set ylabel "max |e|, t >= 10 s"
set key bottom left
do for [tau in "0.001 0.01 0.05 0.1"] {
  set title "tau = ".tau." s"
  sl(c) = (abs(column("tau_s")-(tau+0))<1e-12 && strcol("status") eq "completed") ? column(c) : NaN
  plot s using (sl("gamma2")):(max3(sl("member_max_e_tail_1"), sl("member_max_e_tail_2"), sl("member_max_e_tail_3"))) \
         with linespoints lw 2 pt 7 title "square waves (worst of 3)", \
       s using (sl("gamma2")):(max3(sl("member_max_e_tail_7"), sl("member_max_e_tail_8"), sl("member_max_e_tail_9"))) \
         with linespoints lw 2 pt 9 title "state feedback (worst of 3)", \
       s using (sl("gamma2")):(sl("worst_max_e_tail")) with linespoints lw 2 pt 5 title "NLopt, 20 segments", \
       s using (sl("gamma2")):(sl("bang_bang_max_e_tail")) with linespoints lw 2 pt 11 title "NLopt, bang-bang, 20 switches", \
       s using (sl("gamma2")):(sl("gradient_max_e_tail")) with linespoints lw 2 pt 13 title "gradient ascent, 20,000 pieces", \
       s using (sl("gamma2")):(sl("rigorous_e_bound")) with lines lw 2 dt 2 title "rigorous bound (theory.md section 3)", \
       s using (sl("gamma2")):(sl("psi1_at_r")) with lines lw 1 dt 3 title "Psi1 at argmin r"
}
unset multiplot

# Robustness figures from the sampled studies' CSVs (scripts/results/robustness.sh). Call:
#   gnuplot -e "dir='results/robustness'" studies/robustness/robustness.gp
if (!exists("dir")) dir = "results/robustness"
set datafile separator ","
set terminal pngcairo size 1200,500 font "Sans,10" noenhanced
set grid
done(c) = strcol("status") eq "completed" ? column(c) : NaN

# 1. VI.A over 1,000 random designs Theorem 1 covers: the tail error against each design's own
#    rigorous bound (docs/theory.md section 3), and the distribution of their ratio.
f = dir."/vi_a_designs.csv"
set output dir."/vi_a_designs.png"
set multiplot layout 1,2 title "VI.A, 1,000 Latin-hypercube designs (Lp, Ld, tau, w*, weight period): tail max|e| (t >= 10 s) against the rigorous bound"
set xlabel "rigorous bound on limsup |e| of the design"
set ylabel "simulated max |e|, t >= 10 s"
set key top left
plot f using (done("rigorous_e_bound")):(done("max_e_tail")) with points pt 7 ps 0.4 lc rgb "#1f77b4" title "one design", \
     x with lines lw 2 lc rgb "black" title "the bound (y = x)", \
     0.3*x with lines dt 2 lc rgb "gray40" title "y = 0.3 x"
set xlabel "ratio of the tail error to the bound"
set ylabel "designs per bin of 0.005"
set style fill solid 0.6
bin(v) = 0.005 * floor(v / 0.005) + 0.0025
set xrange [0:0.35]
plot f using (bin(done("ratio_rigorous"))):(1) smooth frequency with boxes lc rgb "#1f77b4" notitle
unset xrange
unset multiplot

# 2. VI.A with an unknown input effectiveness Lambda (outside Theorem 1: no bound exists).
f = dir."/vi_a_lambda.csv"
set output dir."/vi_a_lambda.png"
set multiplot layout 1,2 title "VI.A with an unknown input effectiveness Lambda (outside Theorem 1; no bound applies), 1,000 Latin-hypercube samples"
set xlabel "Lambda"
set ylabel "simulated max |e|, t >= 10 s"
set key top right
plot f using (done("plant.lambda")):(done("max_e_tail")) with points pt 7 ps 0.4 lc rgb "#d62728" title "one sample", \
     0.05 with lines dt 2 lw 2 lc rgb "black" title "threshold 0.05"
set xlabel "Ld (plant.B)"
plot f using (done("plant.B")):(done("max_e_tail")) with points pt 7 ps 0.4 lc rgb "#d62728" title "one sample", \
     0.05 with lines dt 2 lw 2 lc rgb "black" title "threshold 0.05"
unset multiplot

# 3. The GTM left wingtip loss over 400 Monte Carlo samples, for no adaptation, the paper's gains
#    and the tuned gains (the same samples): the roll-rate error, and the probability of recovery.
set output dir."/gtm_left_wingtip.png"
set multiplot layout 1,2 title "GTM T2, left wingtip off at 2 s: 400 samples of damage severity, aileron bandwidth and delay"
set xlabel "damage severity (1: the data's damage)"
set ylabel "max |e_p| over the run (rad/s)"
set key top left
set logscale y
plot dir."/gtm_left_wingtip_nominal.csv" using (done("damage.severity")):(done("max_abs_e_4")) with points pt 7 ps 0.4 lc rgb "gray50" title "no adaptation", \
     dir."/gtm_left_wingtip_paper.csv" using (done("damage.severity")):(done("max_abs_e_4")) with points pt 7 ps 0.4 lc rgb "#ff7f0e" title "DF-MRAC + ALR, paper's gains", \
     dir."/gtm_left_wingtip_tuned.csv" using (done("damage.severity")):(done("max_abs_e_4")) with points pt 7 ps 0.4 lc rgb "#1f77b4" title "DF-MRAC + ALR, tuned gains", \
     0.1 with lines dt 2 lw 2 lc rgb "black" title "recovery threshold 0.1 rad/s"
unset logscale y
set xlabel ""
set ylabel "probability of recovery (Wilson 95 % interval)"
set yrange [0:1.05]
set xrange [0.5:3.5]
set xtics ("no adaptation" 1, "paper's gains" 2, "tuned gains" 3)
set key off
rec(c) = strcol("event") eq "all_at_most" ? column(c) : NaN
plot dir."/gtm_left_wingtip_nominal.probabilities.csv" using (1):(rec("p")):(rec("wilson95_lo")):(rec("wilson95_hi")) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb "gray50", \
     dir."/gtm_left_wingtip_paper.probabilities.csv" using (2):(rec("p")):(rec("wilson95_lo")):(rec("wilson95_hi")) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb "#ff7f0e", \
     dir."/gtm_left_wingtip_tuned.probabilities.csv" using (3):(rec("p")):(rec("wilson95_lo")):(rec("wilson95_hi")) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb "#1f77b4"
unset multiplot

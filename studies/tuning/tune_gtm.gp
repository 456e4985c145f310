# Convergence and the responses of every scenario before and after tuning (GTM: p, q, r).
#   gnuplot -e "dir='OUT'" tune_gtm.gp   (the tuner runs it on its output folder)
# One row per scenario of scenarios.csv; the y range is set by the reference model and the best
# response, so that a start run that diverged leaves the panel (its title says so).
if (!exists("dir")) dir = "."
set datafile separator ","
set grid
stats dir."/scenarios.csv" using 1 nooutput
N = STATS_records
# The panels are the GTM's p, q, r (states 4 to 6): on a smaller plant say so and draw nothing
# (the default figure, with tune.plot left out, draws any plant).
undefine STATS_*
stats dir."/best/trajectory_1.csv" using (column("x_6")) nooutput
if (!exists("STATS_min")) {
  print "error: tune_gtm.gp draws the GTM's p, q, r (states 4 to 6) and this plant has fewer than 6 states; leave tune.plot out for the default figure of any plant"
  exit status 3
}
set table $labels
plot dir."/scenarios.csv" skip 1 using (sprintf("%s%s; best %s", strcol(2), column(6) == 1 ? " (start diverged)" : "", \
     column(7) == 1 ? "diverged" : "completed")) with table
unset table
set terminal pngcairo size 1400,(330 * (N + 1)) font "Sans,10" noenhanced
set output dir."/tuning.png"
set multiplot layout (N + 1),3 title "Tuning: cost per evaluation, and p, q, r of every scenario at the start and best points"
best = 1e300
set logscale y
set xlabel "evaluation"
set ylabel "cost"
set key top right
# A diverged point has no cost (nan in the history): it is not drawn, and the line starts at the
# first completed feasible point.
plot dir."/history.csv" using "evaluation":"cost" with points pt 7 ps 0.5 title "evaluated (completed points)", \
     '' using "evaluation":(best = (column("feasible") == 1 && column("cost") == column("cost") && column("objective") < best ? \
                            column("objective") : best), best < 1e300 ? best : NaN) with lines lw 2 title "best completed feasible so far"
unset logscale y
set multiplot next
set multiplot next
names = "p q r"
set xlabel "t (s)"
do for [k = 1:N] {
  f0 = sprintf("%s/start/trajectory_%d.csv", dir, k)
  f1 = sprintf("%s/best/trajectory_%d.csv", dir, k)
  do for [i = 4:6] {
    set autoscale xy
    stats f1 using (column(sprintf("x_%d", i))) nooutput
    lo = STATS_min; hi = STATS_max
    stats f1 using (column(sprintf("xm_%d", i))) nooutput
    lo = (STATS_min < lo ? STATS_min : lo); hi = (STATS_max > hi ? STATS_max : hi)
    pad = 0.15 * (hi - lo) + 1e-3
    set yrange [lo - pad:hi + pad]
    set ylabel word(names, i - 3)." (rad/s)"
    if (i == 4) { set title sprintf("%d: %s", k, $labels[k]) noenhanced } else { set title sprintf("%d: %s", k, word(names, i - 3)) }
    plot f1 using "t":sprintf("xm_%d", i) with lines lc "black" dt 2 title "reference model", \
         f0 using "t":sprintf("x_%d", i) with lines lw 1.2 lc rgb "#d95f02" title "start", \
         f1 using "t":sprintf("x_%d", i) with lines lw 1.5 lc rgb "#1b9e77" title "best"
  }
}
unset multiplot

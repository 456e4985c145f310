# The GTM ensembles (studies/gtm/ensembles/*.toml) from their statistics files: per run, the median
# and 5-95 % range over 64 members of max |e_p| and TV(u), with the single run of results/gtm/
# (metrics.csv) beside them. Call (scripts/results/gtm.sh):
#   gnuplot -e "dir='results/gtm/ensembles'" studies/gtm/ensembles/ensembles.gp
if (!exists("dir")) dir = "results/gtm/ensembles"
set datafile separator ","
set terminal pngcairo size 1200,520 font "Sans,10" noenhanced
set grid
set logscale y
set format y "%g"
set key outside bottom center horizontal
runs = "nominal_dfmrac nominal_alr lw_dfmrac lw_alr lw_rud10ms_dfmrac lw_rud10ms_alr vt_dfmrac vt_alr vt_realloc_dfmrac vt_realloc_alr lw_alr_printed_gains"
N = words(runs)
set xrange [0.5:N + 0.5]
set xtics rotate by 30 right
set for [k = 1:N] xtics add (word(runs, k) k)
set output dir."/ensembles.png"
set multiplot layout 1,2 title "GTM ensembles: 64 members with initial u, p perturbed by 1e-9 ft/s, 1e-12 rad/s; median and 5-95 % range, and the single run"
do for [panel = 1:2] {
  q = panel == 1 ? "max_abs_e_4" : "tv_u"
  set ylabel (panel == 1 ? "max |e_p| (rad/s)" : "TV(u) over the six commands (deg)")
  plot for [k = 1:N] dir."/".word(runs, k).".stats.csv" using (k):(strcol(1) eq q ? column("q50") : NaN): \
         (strcol(1) eq q ? column("q05") : NaN):(strcol(1) eq q ? column("q95") : NaN) \
         with yerrorbars pt 7 lc rgb "#1f77b4" title (k == 1 ? "ensemble median, 5-95 %" : ""), \
       for [k = 1:N] dir."/../metrics.csv" using (k):(strcol("name") eq word(runs, k) ? column(panel == 1 ? "max_abs_e_4" : "tv_u") : NaN) \
         with points pt 2 ps 1.5 lc rgb "#d62728" title (k == 1 ? "the single run (results/gtm/metrics.md)" : "")
}
unset multiplot

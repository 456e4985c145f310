# Figures 3-14 of Yucelen & Calise (2011) from the CSVs of paper.toml, in the paper's arrangement:
# three stacked panels, r and x / u / ideal and estimated weight; two columns where the paper
# compares two MRAC gains. Call: gnuplot -e "dir='results/paper'" studies/paper/paper.gp
if (!exists("dir")) dir = "results/paper"
set datafile separator ","
set terminal pngcairo size 900,900 font "Sans,10" noenhanced
set grid
set key top right

# One column of three panels for run `r`, over [t0, t1], with titles prefixed by `tag`.
panel_rx(r, tag) = sprintf("plot '%s/%s/trajectory.csv' using 't':'r_1' with lines lw 1.5 dt 2 lc rgb '#d62728' title 'r(t)', '' using 't':'x_1' with lines lw 1.5 lc rgb '#1f77b4' title 'x(t)'", dir, r)
panel_u(r, tag) = sprintf("plot '%s/%s/trajectory.csv' using 't':'u_1' with lines lw 1 lc rgb '#1f77b4' title 'u(t)'", dir, r)
panel_w(r, tag) = sprintf("plot '%s/%s/trajectory.csv' using 't':'w_1_1' with lines lw 1.5 dt 2 lc rgb '#d62728' title 'ideal weight', '' using 't':'what_1_1' with lines lw 1 lc rgb '#1f77b4' title 'estimated weight'", dir, r)

single(fig, r, title, t0, t1) = sprintf("set output '%s/%s.png'; set multiplot layout 3,1 title '%s'; set xrange [%g:%g]; set xlabel 't (s)'; set ylabel 'r(t), x(t)'; %s; set ylabel 'u(t)'; %s; set ylabel 'weight'; %s; unset multiplot; unset output", dir, fig, title, t0, t1, panel_rx(r, ''), panel_u(r, ''), panel_w(r, ''))

double(fig, ra, rb, ta, tb, title) = sprintf("set output '%s/%s.png'; set terminal pngcairo size 1400,900 noenhanced; set multiplot layout 3,2 title '%s'; set xrange [0:20]; set xlabel 't (s)'; set ylabel 'r(t), x(t)'; set title '%s'; %s; set title '%s'; %s; set title ''; set ylabel 'u(t)'; %s; %s; set ylabel 'weight'; %s; %s; unset multiplot; unset output; set terminal pngcairo size 900,900 noenhanced", dir, fig, title, ta, panel_rx(ra, ''), tb, panel_rx(rb, ''), panel_u(ra, ''), panel_u(rb, ''), panel_w(ra, ''), panel_w(rb, ''))

eval single("fig03_square_nominal", "a_square_nominal", "Fig. 3: nominal controller, square-wave ideal weight", 0, 20)
eval double("fig04_square_mrac", "a_square_mrac_1e2", "a_square_mrac_1e4", "MRAC, Gamma = 1e2", "MRAC, Gamma = 1e4", "Fig. 4: standard MRAC, square-wave ideal weight")
eval single("fig05_square_dfmrac", "a_square_dfmrac", "Fig. 5: DF-MRAC (tau = 0.01 s, Omega1 = 0.5, gamma2 = 200), square-wave ideal weight", 0, 20)
eval double("fig06_chirp_mrac", "a_chirp_mrac_1e2", "a_chirp_mrac_1e4", "MRAC, Gamma = 1e2", "MRAC, Gamma = 1e4", "Fig. 6: standard MRAC, chirp ideal weight (0.5 to 50 rad/s)")
eval single("fig07_chirp_dfmrac", "a_chirp_dfmrac", "Fig. 7: DF-MRAC, chirp ideal weight (0.5 to 50 rad/s)", 0, 20)
eval single("fig08_chirp_dfmrac_zoom", "a_chirp_dfmrac", "Fig. 8: DF-MRAC, chirp ideal weight, high-frequency end", 18, 20)
eval single("fig09_noise_dfmrac", "a_noise_dfmrac", "Fig. 9: DF-MRAC, band-limited white-noise ideal weight", 0, 20)
eval single("fig10_noise_dfmrac_zoom", "a_noise_dfmrac", "Fig. 10: DF-MRAC, band-limited white-noise ideal weight (detail)", 10, 12)

# VI.B: x against r, u, and the three weights of sigma = [1, x, x_i].
panel_w3(r) = sprintf("plot for [i=1:3] '%s/%s/trajectory.csv' using 't':sprintf('w_%d_1', i) with lines lw 1.5 dt 2 lc i title sprintf('ideal W_%d', i), for [i=1:3] '' using 't':sprintf('what_%d_1', i) with lines lw 1 lc i title sprintf('estimated W_%d', i)", dir, r)
vib(fig, r, title) = sprintf("set output '%s/%s.png'; set multiplot layout 3,1 title '%s'; set xrange [0:20]; set xlabel 't (s)'; set ylabel 'r(t), x(t)'; %s; set ylabel 'u(t)'; %s; set ylabel 'weights'; set key outside right; %s; set key inside top right; unset multiplot; unset output", dir, fig, title, panel_rx(r, ''), panel_u(r, ''), panel_w3(r))
eval vib("fig11_b_mrac_20", "b_mrac_20", "Fig. 11 (left): standard MRAC, Gamma = 20, PI nominal controller")
eval vib("fig11_b_mrac_200", "b_mrac_200", "Fig. 11 (right): standard MRAC, Gamma = 200, PI nominal controller")
eval vib("fig12_b_dfmrac", "b_dfmrac", "Fig. 12: DF-MRAC, PI nominal controller")

# VI.C: add the input-uncertainty estimate d_hat against its ideal value d = -9.
eval single("fig13_c_dfmrac_w_only", "c_dfmrac_w_only", "Fig. 13: DF-MRAC with (19) only, Lambda = 0.1", 0, 20)
panel_d(r) = sprintf("plot '%s/%s/trajectory.csv' using 't':'dhat_1' with lines lw 1 lc rgb '#1f77b4' title 'estimated d', -9 with lines dt 2 lc rgb '#d62728' title 'ideal d = -9'", dir, r)
set output dir."/fig14_c_dfmrac_input_law.png"
set terminal pngcairo size 900,1100 noenhanced
set multiplot layout 4,1 title "Fig. 14: DF-MRAC with (19) and (58), Lambda = 0.1"
set xrange [0:20]
set xlabel "t (s)"
set ylabel "r(t), x(t)"
eval panel_rx("c_dfmrac_input_law", "")
set ylabel "u(t)"
eval panel_u("c_dfmrac_input_law", "")
set ylabel "weight"
eval panel_w("c_dfmrac_input_law", "")
set ylabel "d"
eval panel_d("c_dfmrac_input_law")
unset multiplot
unset output

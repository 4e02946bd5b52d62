// Daubechies discrete wavelet transform (db1, db2, db8): 1-D and 2-D, forward and inverse, in
// PyWavelets'/MATLAB's conventions so results compare coefficient by coefficient.
#pragma once

#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

namespace hotgauge::fusion {

// The paper's DWT2, DWT4 and DWT16: Daubechies wavelets with 2, 4 and 16 filter coefficients.
enum class Wavelet { Db1, Db2, Db8 };

// How the signal continues past its ends.
//  Symmetric: half-sample symmetric (x[-1] = x[0], ...), PyWavelets "symmetric" = MATLAB "sym",
//    MATLAB's default and so what the paper's wavedec2 used; floor((N + L - 1) / 2) coefficients.
//  Periodization: periodic, ceil(N / 2) coefficients (odd N: the last sample repeated first),
//    PyWavelets "periodization" = MATLAB "per".
enum class DwtBoundary { Symmetric, Periodization };

// Decomposition / reconstruction filters (PyWavelets' dec_lo, dec_hi, rec_lo, rec_hi order).
struct WaveletFilters {
    int taps = 0;
    const double* decLo = nullptr;
    const double* decHi = nullptr;
    const double* recLo = nullptr;
    const double* recHi = nullptr;
};

[[nodiscard]] WaveletFilters waveletFilters(Wavelet w);
[[nodiscard]] int waveletTaps(Wavelet w);
[[nodiscard]] const char* waveletName(Wavelet w);  // "db1", "db2", "db8"

// Coefficients per band after one level on n samples; length one inverse level gives back
// (PyWavelets' idwt length: symmetric 2n - L + 2, periodization 2n).
[[nodiscard]] int dwtLength(int n, int taps, DwtBoundary b);
[[nodiscard]] int idwtLength(int coeffs, int taps, DwtBoundary b);

// One level, 1-D, in double (the reference path the tests compare with PyWavelets).
void dwt1d(std::span<const double> x, Wavelet w, DwtBoundary b, std::vector<double>& cA,
           std::vector<double>& cD);
// cA and cD must have the same length; x gets idwtLength(cA.size()).
void idwt1d(std::span<const double> cA, std::span<const double> cD, Wavelet w, DwtBoundary b,
            std::vector<double>& x);

// One 2-D level as pywt.dwt2: cA = low/low; cH = low along rows (axis 1), high along columns
// (axis 0); cV = high along rows, low along columns; cD = high/high.
struct Dwt2Bands {
    cv::Mat cA, cH, cV, cD;
};

// x: one channel, CV_32F or CV_64F (the bands get the same depth). Reentrant.
void dwt2(const cv::Mat& x, Wavelet w, DwtBoundary b, Dwt2Bands& out);
// Bands of equal size and depth; x gets idwtLength() of each dimension (pywt.idwt2).
void idwt2(const Dwt2Bands& in, Wavelet w, DwtBoundary b, cv::Mat& x);

}  // namespace hotgauge::fusion

#include <tetcast/render/detail/preintegration_table.h>

#include <map>
#include <mutex>

#include <tetcast/core/error.h>
#include <tetcast/render/detail/segment_weights.h>

namespace tetcast {

PreintegrationTable::PreintegrationTable(int size) {
    if (size < MIN_SIZE || size > MAX_SIZE) {
        fail<ValueError>("preintegration table: size ", size, " is outside [", MIN_SIZE, ", ",
                         MAX_SIZE, "]");
    }
    mSize = size;
    mScale = double(size - 1);
    mPsi.assign(std::size_t(size) * size, 0.0f);
    // Depth of each node; the last one (gamma = 1) is infinite and its Psi is 0.
    std::vector<double> depth(size);
    for (int i = 0; i + 1 < size; ++i) depth[i] = depthOf(double(i) / mScale);
    for (int i = 0; i + 1 < size; ++i) {
        for (int j = 0; j + 1 < size; ++j) {
            mPsi[std::size_t(i) * size + j] = float(meanTransmittance(depth[i], depth[j]));
        }
    }
}

std::shared_ptr<const PreintegrationTable> PreintegrationTable::shared(int size) {
    static std::mutex mutex;
    static std::map<int, std::weak_ptr<const PreintegrationTable>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    std::weak_ptr<const PreintegrationTable>& slot = cache[size];
    std::shared_ptr<const PreintegrationTable> table = slot.lock();
    if (!table) {
        table = std::make_shared<const PreintegrationTable>(size);
        slot = table;
    }
    return table;
}

}  // namespace tetcast

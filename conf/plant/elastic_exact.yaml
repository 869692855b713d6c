# Model A (§4.2): massless spring-damper cables, exact and momentum-consistent. READING: the
# paper writes Lee's rigid-coupled equations plus a length equation (plant=paper_rigid_coupled).
model: elastic_exact
cable_unilateral: false  # paper-literal: bilateral spring (no slack switching)

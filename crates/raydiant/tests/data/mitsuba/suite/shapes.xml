<scene version="3.0.0">
	<!-- a cube turned and scaled, a disk by a matrix, a small sphere by its to_world -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 2, 6" target="0, 0.5, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>
	</shape>
	<shape type="cube">
		<transform name="to_world"><scale x="0.5" y="0.7" z="0.5"/><rotate y="1" angle="30"/><translate x="-1.2" y="0.7"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.2"/></bsdf>
	</shape>
	<shape type="disk">
		<transform name="to_world"><matrix value="0.7 0 0 1.2  0 0 -0.7 0.01  0 0.7 0 0.5  0 0 0 1"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.8, 0.8"/></bsdf>
	</shape>
	<shape type="sphere">
		<transform name="to_world"><scale value="0.4"/><translate x="0.3" y="0.4" z="1.2"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.4, 0.9"/></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>

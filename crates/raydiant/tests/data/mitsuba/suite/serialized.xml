<scene version="3.0.0">
	<!-- Mitsuba's serialized meshes: two in one file, picked by shape_index (the first without normals, made smooth; the second with its own) -->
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
	<shape type="serialized">
		<string name="filename" value="meshes.serialized"/>
		<transform name="to_world"><scale value="0.8"/><translate x="-0.9" y="0.8"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.5, 0.3"/></bsdf>
	</shape>
	<shape type="serialized">
		<string name="filename" value="meshes.serialized"/>
		<integer name="shape_index" value="1"/>
		<transform name="to_world"><rotate x="1" angle="-60"/><translate x="1.1" y="0.9"/></transform>
		<bsdf type="roughconductor"><string name="material" value="Au"/><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
